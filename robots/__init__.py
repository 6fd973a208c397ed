"""Robot descriptions shipped with the project: one YAML file per robot (see ima.robot)."""
