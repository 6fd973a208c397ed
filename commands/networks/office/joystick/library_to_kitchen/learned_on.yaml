# what this model was learned on; `ima run` and `ima evaluate` default to it
robot:
  name: scooter
  sha256: 3ace9822be2c40a635b3b1acb420033467891eb31d965ee13f1fba0fee8a7072
  file: robot.yaml
topics:
  laser: /laser
  sonar: /sonar
  odom: /odom
  dmu: /dmu
  compass: /compass
  camera: /camera
  cmd: /cmd
  teleop: /teleop
clock: simulator
route: library_to_kitchen
world:
  name: office
from: library
to: kitchen
