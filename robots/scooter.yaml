# Scooter, the thesis's robot: an RWI ATRV-Jr of Vanderbilt's Intelligent Robotics Lab.
# A skid-steer base driven as a unicycle, with a SICK LMS-200 laser on the front deck, a ring
# of 17 Polaroid sonars, wheel odometry, a DMU (inertial unit, 15 components), a KVH C100
# compass and a colour camera. The simulator builds the same robot from this file.
robot: scooter
description: RWI ATRV-Jr "Scooter" (thesis Ch. VII)
teleop_topic: /teleop
base:
  footprint: {length: 1.0, width: 0.7}   # m, centred on the centre of rotation
  mass: 45.0
  max_v: 0.5                    # m/s forward
  max_v_back: 0.3               # m/s backing
  max_omega: 1.0                # rad/s, turning on the spot
  cmd_topic: /cmd
  cmd_timeout: 0.5              # s: the base stops this long after its last command
sensors:
  laser:                        # SICK LMS-200: 181 beams over the front half-plane
    topic: /laser
    frame_id: laser
    rate: 10
    mount: {x: 0.30, z: 0.45}
    beams: 181
    angle_min_deg: -90
    angle_max_deg: 90
    range_max: 8.0
    resolution: 0.01
    noise: 0.005
  sonar:                        # 17 Polaroid transducers: 13 across the front, 4 round the back
    topic: /sonar
    frame_id: sonar
    rate: 10
    cone_deg: 25
    range_min: 0.5
    range_max: 10.0
    resolution: 0.01
    ros_type: sensor_msgs/msg/PointCloud   # one cloud per sweep, as ROSARIA publishes the ring
    transducers:
      - {x: 0.438541, y: -0.285317, yaw_deg: -72}
      - {x: 0.450000, y: -0.259808, yaw_deg: -60}
      - {x: 0.460148, y: -0.222943, yaw_deg: -48}
      - {x: 0.468541, y: -0.176336, yaw_deg: -36}
      - {x: 0.474813, y: -0.122021, yaw_deg: -24}
      - {x: 0.478689, y: -0.062374, yaw_deg: -12}
      - {x: 0.480000, y: 0.000000, yaw_deg: 0}
      - {x: 0.478689, y: 0.062374, yaw_deg: 12}
      - {x: 0.474813, y: 0.122021, yaw_deg: 24}
      - {x: 0.468541, y: 0.176336, yaw_deg: 36}
      - {x: 0.460148, y: 0.222943, yaw_deg: 48}
      - {x: 0.450000, y: 0.259808, yaw_deg: 60}
      - {x: 0.438541, y: 0.285317, yaw_deg: 72}
      - {x: 0.0, y: 0.35, yaw_deg: 90}      # left side
      - {x: -0.5, y: 0.2, yaw_deg: 165}     # back, left
      - {x: -0.5, y: -0.2, yaw_deg: -165}   # back, right
      - {x: 0.0, y: -0.35, yaw_deg: -90}    # right side
  odom:
    topic: /odom
    frame_id: odom
    rate: 10
  dmu:                          # the DMU: displacement, velocity, acceleration, attitude, rates
    topic: /dmu
    frame_id: dmu
    rate: 10
  compass:                      # KVH C100
    topic: /compass
    frame_id: compass
    rate: 3
    noise_deg: 0.3
  camera:
    topic: /camera
    frame_id: camera
    rate: 3
    mount: {x: 0.2, z: 1.0}
    width: 160
    height: 120
    hfov_deg: 85
    encoding: rgb8
