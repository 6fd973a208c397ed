# The simulated Scooter under its reflexes: a commanding layer (here a cruise at a fixed twist;
# the sequencer or a teleoperator in other graphs) -> motor schema (avoidance) -> drive base
# (subsumption, deadman, emergency stop, limits) -> simulator.
#   ima launch sim-drive
graph: sim-drive
clock: sim
clock_owner: sim
lockstep: true
agents:
  sim:
    kind: simulator
    rate: 30                       # physics steps per second; each tick is one step
    params:
      world: fgh3
      start: [3.0, 0.0, 0.0]       # the south corridor, heading east
      seed: 1
      people: false
      camera: false
      rates: {laser: 10, sonar: 10, odometry: 10, pose: 10, dmu: 3, compass: 3}
      boxes: [[9.0, 0.5, 0.5, 0.5], [14.0, -0.5, 0.5, 0.5]]
    inputs: {cmd: drive/cmd}
  cruise:
    kind: agents.behavior.cruise:CruiseAgent
    params: {v: 0.5, omega: 0.0, rate: 10, goal: [20.0, 0.0]}
  avoid:
    kind: motor-schema
    params:
      rate: 10
      laser_origin: [0.30, 0.0]
      sonar_origins: &sonar_origins
        [[0.4385, -0.2853], [0.45, -0.2598], [0.4601, -0.2229], [0.4685, -0.1763],
         [0.4748, -0.122], [0.4787, -0.0624], [0.48, 0.0], [0.4787, 0.0624], [0.4748, 0.122],
         [0.4685, 0.1763], [0.4601, 0.2229], [0.45, 0.2598], [0.4385, 0.2853], [0.0, 0.35],
         [-0.5, 0.2], [-0.5, -0.2], [0.0, -0.35]]
    inputs:
      desired: cruise/cmd
      goal: cruise/goal
      pose: sim/pose
      laser: sim/laser
      sonar: sim/sonar
  drive:
    kind: drive
    rate: 20
    params:
      layers: [teleop, auto]       # highest priority first
      timeout: 0.5                 # deadman, seconds of graph clock
      stop_distance: 0.5           # the emergency stop: a behaviour parameter, fixed here
      half_length: 0.5             # the simulated body, 1.0 m x 0.7 m
      half_width: 0.35
      laser_origin: [0.30, 0.0]
      sonar_origins: *sonar_origins
    inputs:
      auto: avoid/cmd
      laser: sim/laser
      sonar: sim/sonar
