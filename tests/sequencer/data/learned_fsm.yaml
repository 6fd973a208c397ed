# learned by `ima learn`; data only, read with sequencer.fsm.spec.read_fsm
ima_fsm: 1
world: synthetic
route: route1
tau: 0.333333
initial: e1
accepting: [e4]
states:
- name: e1
  behavior:
    name: move_forward
    params: {v: 0.390412}
  duration: {mean: 17.0, max: 18.666667, std: 1.545603}
  distance: {mean: 6.551704, max: 7.221507, std: 0.622497}
  signature: {compass: 40.107536, laser.longest_segment: 22.446373}
  heading: {compass: 40.056, spread: 1.632}
  rotation: {mean: -0.001538, std: 0.007965}
  profile:
    at: [0.0, 0.333333, 1.0]
    features:
      compass: [40.26517, 40.187912, 40.338361]
      dmu.vx: [0.1, 0.2, 0.3]
    spread:
      compass: [1.660094, 1.660094, 1.983352]
    heading: [0.002615, -0.000388, 0.000333]
- name: e2
  behavior:
    name: turn
    params: {v: 0.1499, omega: 0.2269}
  duration: {mean: 7.0, max: 8.333333, std: 1.027402}
  distance: {mean: 1.01392, max: 1.218092, std: 0.159195}
  signature: {dmu.yaw_rate: 0.218648}
  profile:
    at: [0.0, 1.0]
    features:
      dmu.yaw_rate: [0.01, 0.2]
- name: e3
  behavior:
    name: stop
    params: {}
  duration: {mean: 3.0, max: 3.5, std: 0.5}
  distance: {mean: 0.0, max: 0.0, std: 0.0}
  signature: {}
- name: e4
  behavior:
    name: move_forward
    params: {v: 0.4}
  duration: {mean: 9.0, max: 10.1, std: 0.7}
  distance: {mean: 3.5, max: 3.9, std: 0.25}
  signature: {laser.longest_segment: 12.5}
transitions:
- source: e1
  dest: e2
  boundary: 1
  vote: 0.555556
  agree: 2
  guards:
  - {feature: laser.longest_segment, form: level, level: 30.123457, direction: rising, before: 28.888889,
    after: 32.123457, tolerance: 0.333333, smoothing: 3, confirm: 2, weight: 0.666667}
  - {feature: compass, form: change, level: 360.0, direction: falling, before: 358.765432, after: 362.0,
    tolerance: 0.333333, smoothing: 3, confirm: 2, weight: 0.333333}
  arm_distance: 4.812346
  max_distance: 9.777778
- source: e2
  dest: e3
  boundary: 2
  vote: 0.5
  guards: []
  arm_distance: 0.0
  max_distance: 1.01392
- source: e3
  dest: e4
  boundary: 3
  vote: 0.5
  guards: []
  arm_distance: 0.0
  max_duration: 3.0
end:
  state: e4
  guards:
  - {feature: laser.longest_segment, form: level, level: 8.0, direction: falling, before: 6.765432, after: 10.0,
    tolerance: 0.333333, smoothing: 5, confirm: 3, weight: 1.0}
  vote: 0.75
  lead: 1.5
  distance: {mean: 3.5, tolerance: 0.5, arm: 2.05, max: 6.0}
