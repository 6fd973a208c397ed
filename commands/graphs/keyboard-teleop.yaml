# Keyboard teleoperation of the simulated Scooter, in real time, recorded like a scripted trial.
# Arrow keys or WASD step v and omega, space stops, q ends the trial. The usual way:
#   ima teach --world fgh3 --route route1 --keyboard --out data/mine
# (the graph runs inline, paced to the wall clock, reading this terminal). As processes, the
# simulator paces itself (no lockstep) and the keyboard agent is told which terminal to read:
#   ima launch keyboard-teleop --set keyboard.terminal=$(tty)
graph: keyboard-teleop
clock: sim
clock_owner: simulator
lockstep: false
agents:
  simulator:
    kind: simulator
    rate: 30
    params:
      world: fgh3
      route: route1
      seed: 0
      lighting: day
      robot: scooter
      rates: {laser: 3, sonar: 3, odom: 3, dmu: 3, compass: 3, camera: 3, pose: 10}
    inputs:
      cmd: drive/cmd
  drive:
    kind: drive
    rate: 20
    params:
      robot: scooter
      layers: [teleop]
      timeout: 0.5
      sensor_timeout: 0.7          # two periods of the 3 Hz laser and sonar above
    inputs:
      teleop: keyboard/cmd
      laser: simulator/laser
      sonar: simulator/sonar
  keyboard:
    kind: keyboard-teleop
    rate: 10
    params:
      robot: scooter
      v_step: 0.05
      omega_step: 0.1
    inputs:
      pose: simulator/pose
      odom: simulator/odom
  recorder:
    kind: recorder
    params:
      path: data/keyboard/trial_000.mcap
      world: fgh3
      route: route1
      lighting: day
      seed: 0
      operator: keyboard
      trial: 0
      sample_period: 0.3333333333333333
    inputs:
      cmd: drive/cmd
      teleop: keyboard/cmd
      laser: simulator/laser
      sonar: simulator/sonar
      odom: simulator/odom
      dmu: simulator/dmu
      compass: simulator/compass
      camera: simulator/camera
      pose: simulator/pose
      contact: simulator/contact
