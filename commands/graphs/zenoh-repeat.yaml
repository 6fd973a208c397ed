# Repeating a taught route on a real robot: the learned FSM drives it over a ROS 2 link on Zenoh.
# link (the robot's sensors from zenoh-bridge-ros2dds, its base's twist back) -> features ->
# sequencer (the FSM) -> motor schema (potential-field avoidance under every behaviour) ->
# drive (auto layer under teleop; deadman and emergency stop) -> link.
# The robot's time is the graph's: a wall clock, no lockstep. `ima run --link zenoh` loads it:
#   ima run --fsm models/route1/fsm.yaml --link zenoh --connect tcp/192.0.2.7:7447
#   ima launch zenoh-repeat --set link.connect=[tcp/192.0.2.7:7447] --set sequencer.fsm=...
graph: zenoh-repeat
clock: wall
agents:
  link:
    kind: zenoh-link
    restart: on-failure            # back within 0.5 s, at most 3 times in 30 s
    rate: 10                       # status and staleness; readings go out as they arrive
    params:
      robot: scooter               # which topics, types, frames (robots/scooter.yaml)
      connect: [tcp/127.0.0.1:7447]
      stale_after: 0.5             # s without a scan: the commands going out become stops
    inputs:
      cmd: drive/cmd
  features:
    kind: features
    restart: on-failure            # back within 0.5 s, at most 3 times in 30 s
    rate: 3                        # 1 / tau of the FSM file
    params:
      jpeg_quality: 90             # raw frames as the recorder stored them for learning
    inputs:
      laser: link/laser
      sonar: link/sonar
      odom: link/odom
      dmu: link/dmu
      compass: link/compass
      camera: link/camera
  sequencer:
    kind: sequencer
    restart: on-failure            # back within 0.5 s, at most 3 times in 30 s
    rate: 10
    params:
      fsm: models/route1/fsm.yaml
      start: initial
      watchdog: 2.0
    inputs:
      features: features/features
      laser: link/laser
      sonar: link/sonar
      dmu: link/dmu
      compass: link/compass
      odom: link/odom
      drive: drive/status          # a refused turn: back off, then turn again
  schema:
    kind: motor-schema
    restart: on-failure            # back within 0.5 s, at most 3 times in 30 s
    rate: 10
    params:
      robot: scooter
      hold_while_avoiding: true    # a straight's corrections wait while passing an obstacle
      timeout: 0.25                # 2.5 of the sequencer's periods: then one stop, then silence
    inputs:
      desired: sequencer/cmd
      state: sequencer/state
      laser: link/laser
      sonar: link/sonar
      odom: link/odom
  drive:
    kind: drive
    restart: on-failure            # back within 0.5 s, at most 3 times in 30 s
    rate: 20
    params:
      robot: scooter
      layers: [teleop, auto]       # a person's teleop (e.g. Foxglove's panel) over the FSM
      timeout: 0.5
      stop_distance: 0.5
    inputs:
      auto: schema/cmd
      laser: link/laser
      sonar: link/sonar
