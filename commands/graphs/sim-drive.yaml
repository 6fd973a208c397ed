# A simulated robot (Scooter, robots/scooter.yaml) under its reflexes: a commanding layer (here a cruise at a fixed twist;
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
      robot: scooter               # body, limits and sensors from robots/scooter.yaml
      rates: {laser: 10, sonar: 10, odom: 10, pose: 10, dmu: 3, compass: 3}
      boxes: [[9.0, 0.5, 0.5, 0.5], [14.0, -0.5, 0.5, 0.5]]
    inputs: {cmd: drive/cmd}
  cruise:
    kind: agents.behavior.cruise:CruiseAgent
    params: {v: 0.5, omega: 0.0, rate: 10, goal: [20.0, 0.0]}
  avoid:
    kind: motor-schema
    params:
      robot: scooter
      rate: 10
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
      robot: scooter               # the body and where the range sensors sit
      layers: [teleop, auto]       # highest priority first
      timeout: 0.5                 # deadman, seconds of graph clock
      stop_distance: 0.5           # the emergency stop: a behaviour parameter, fixed here
    inputs:
      auto: avoid/cmd
      laser: sim/laser
      sonar: sim/sonar
