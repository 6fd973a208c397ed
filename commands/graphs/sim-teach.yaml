# Teaching in simulation: a scripted operator drives route 1 of fgh3 through the drive base (so the
# reflexes still protect the robot) while the recorder writes every sensor and command to MCAP.
# `ima teach` loads this graph and overrides the world, route, start, seed, lighting and output
# file per trial; as it stands it records one trial:
#   ima launch --inline sim-teach
graph: sim-teach
clock: sim
clock_owner: simulator
lockstep: true
agents:
  simulator:
    kind: simulator
    rate: 30                     # physics steps per simulated second
    params:
      world: fgh3
      robot: scooter             # body, limits and sensors from robots/scooter.yaml
      route: route1              # start at the route's start pose
      seed: 0
      lighting: day
      rates:                     # the thesis logged every sensor at 3 Hz
        laser: 3
        sonar: 3
        odom: 3
        dmu: 3
        compass: 3
        camera: 3
        pose: 10                 # the operator's eye: a person watches continuously
    inputs:
      cmd: drive/cmd
  drive:
    kind: drive
    rate: 20
    params:
      robot: scooter
      layers: [teleop]
      timeout: 0.5               # deadman: the base stops when the operator goes quiet
      sensor_timeout: 0.7        # two periods of the 3 Hz laser and sonar the teach records
    inputs:
      teleop: operator/cmd
      laser: simulator/laser
      sonar: simulator/sonar
  operator:
    kind: scripted-operator
    rate: 10
    params:
      world: fgh3
      route: route1
      robot: scooter
      style: careful
      seed: 0
    inputs:
      pose: simulator/pose
  recorder:
    kind: recorder
    params:
      path: data/route1/trial_000.mcap
      world: fgh3
      route: route1
      lighting: day
      seed: 0
      operator: careful
      trial: 0
      sample_period: 0.3333333333333333
    inputs:
      cmd: drive/cmd             # what the base was told to do, after arbitration
      teleop: operator/cmd       # what the operator asked for
      laser: simulator/laser
      sonar: simulator/sonar
      odom: simulator/odom
      dmu: simulator/dmu
      compass: simulator/compass
      camera: simulator/camera
      pose: simulator/pose
      contact: simulator/contact
