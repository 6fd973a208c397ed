"""Graph files shipped with the project: teach, repeat, teleoperation and framework demos."""
