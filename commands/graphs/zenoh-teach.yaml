# Teaching on a real robot: the operator's twist comes from the robot side (a joystick or
# teleop node publishing geometry_msgs/Twist on the description's teleop topic), passes the
# drive (deadman, emergency stop) and goes back to the base, while the recorder writes every
# sensor and command to MCAP. `ima teach --link zenoh` loads it once per trial:
#   ima teach --link zenoh --connect tcp/192.0.2.7:7447 --route route1 --out data/route1
graph: zenoh-teach
clock: wall
agents:
  link:
    kind: zenoh-link
    rate: 10
    params:
      robot: scooter
      connect: [tcp/127.0.0.1:7447]
      teleop: true                 # the operator's own command, from the robot's teleop topic
      stale_after: 0.5
    inputs:
      cmd: drive/cmd
  drive:
    kind: drive
    rate: 20
    params:
      robot: scooter
      layers: [teleop]
      timeout: 0.5
    inputs:
      teleop: link/teleop
      laser: link/laser
      sonar: link/sonar
  recorder:
    kind: recorder
    params:
      path: data/route1/trial_000.mcap
      world: fgh3
      route: route1
      operator: robot-teleop
      trial: 0
      sample_period: 0.3333333333333333
    inputs:
      cmd: drive/cmd
      teleop: link/teleop
      laser: link/laser
      sonar: link/sonar
      odom: link/odom
      dmu: link/dmu
      compass: link/compass
      camera: link/camera
      pose: link/pose
