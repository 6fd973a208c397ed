# Repeating a taught route in simulation: the learned FSM drives Scooter on its own.
# simulator (hardware and clock) -> features (the learner's candidate features, live, at tau)
# -> sequencer (the FSM: guards, vote, watchdog; each state's behaviour) -> motor schema (the
# potential field under every behaviour: obstacle avoidance summed with the behaviour's wish)
# -> drive (auto layer, under teleop; deadman and emergency stop) -> simulator.
# `ima run` loads this graph and overrides the world, route, start, seed and FSM file:
#   ima run --world fgh3 --fsm models/route1/fsm.yaml
#   ima launch sim-repeat --set sequencer.fsm=models/route1/fsm.yaml
graph: sim-repeat
clock: sim
clock_owner: simulator
lockstep: true
agents:
  simulator:
    kind: simulator
    rate: 30                       # physics steps per simulated second
    params:
      world: fgh3
      robot: scooter               # body, limits and sensors from robots/scooter.yaml
      route: route1                # start at the route's start pose
      seed: 0
      lighting: day
      rates:                       # range sensors and headings fast for the closed loops;
        laser: 10                  # the features agent samples them at tau all the same
        sonar: 10
        odom: 10
        dmu: 10
        compass: 3
        camera: 3
        pose: 10                   # ground truth, for evaluation only
    inputs:
      cmd: drive/cmd
  features:
    kind: features
    restart: on-failure            # back within 0.5 s, at most 3 times in 30 s
    rate: 3                        # 1 / tau of the FSM file
    params:
      jpeg_quality: 90             # frames as the recorder stored them for learning
    inputs:
      laser: simulator/laser
      sonar: simulator/sonar
      odom: simulator/odom
      dmu: simulator/dmu
      compass: simulator/compass
      camera: simulator/camera
  sequencer:
    kind: sequencer
    restart: on-failure            # back within 0.5 s, at most 3 times in 30 s
    rate: 10
    params:
      fsm: models/route1/fsm.yaml
      start: initial               # initial | auto (where the features match best) | a state name
      watchdog: 2.0                # x the longest demonstration, in time or distance
    inputs:
      features: features/features
      laser: simulator/laser
      sonar: simulator/sonar
      dmu: simulator/dmu
      compass: simulator/compass
      odom: simulator/odom
      drive: drive/status          # a refused turn: back off, then turn again
  schema:
    kind: motor-schema
    restart: on-failure            # back within 0.5 s, at most 3 times in 30 s
    rate: 10
    params:
      robot: scooter               # the body and where the range sensors sit
      hold_while_avoiding: true    # a straight's corrections wait while passing an obstacle
      timeout: 0.25                # 2.5 of the sequencer's periods: then one stop, then silence
    inputs:
      desired: sequencer/cmd       # what the behaviour asks for; a baseline's in its place
      state: sequencer/state       # which behaviour that is
      laser: simulator/laser
      sonar: simulator/sonar
      odom: simulator/odom
  drive:
    kind: drive
    restart: on-failure            # back within 0.5 s, at most 3 times in 30 s
    rate: 20
    params:
      robot: scooter               # the body and where the range sensors sit
      layers: [teleop, auto]       # highest priority first; the FSM drives 'auto'
      timeout: 0.35                # deadman: the base stops within 0.5 s of the sequencer's
                                   # last command (its 10 Hz ticks, the drive's, the base's step)
      stop_distance: 0.5
    inputs:
      auto: schema/cmd
      laser: simulator/laser
      sonar: simulator/sonar
