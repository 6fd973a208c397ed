# A TurtleBot 3 Burger (ROBOTIS): a small differential-drive base with the LDS-01 360-degree
# lidar, the OpenCR board's IMU (gyroscope and accelerometer, no magnetometer in use), wheel
# odometry and a Raspberry Pi camera at 320x240. Dimensions, limits, mounts and topics as in
# ROBOTIS's specification and turtlebot3_description (turtlebot3_burger.urdf): body
# 138 x 178 mm (L x W), 1 kg, 0.22 m/s, 2.84 rad/s; base_scan 32 mm behind the wheel axle at
# 172 mm, imu_link at 68 mm. The footprint is written centred on the axle (the real body sits
# 32 mm behind it). The simulator builds the same robot from this file.
robot: turtlebot3
description: TurtleBot 3 Burger (LDS-01 lidar, IMU, Raspberry Pi camera)
teleop_topic: /teleop
base:
  footprint: {length: 0.14, width: 0.18}  # m
  mass: 1.0
  max_v: 0.22                   # m/s
  max_omega: 2.84               # rad/s
  cmd_topic: /cmd_vel
  cmd_type: geometry_msgs/msg/Twist
  cmd_timeout: 0.5
  frame_id: base_footprint
sensors:
  laser:                        # LDS-01 (HLS-LFCD2): 360 beams, 1 degree apart, 0.12 to 3.5 m
    topic: /scan
    frame_id: base_scan
    ros_type: sensor_msgs/msg/LaserScan
    rate: 5
    mount: {x: -0.032, z: 0.182}
    beams: 360
    angle_min_deg: 0
    angle_max_deg: 359
    range_min: 0.12
    range_max: 3.5
    resolution: 0.015
    noise: 0.01
  odom:
    topic: /odom
    frame_id: odom
    child_frame_id: base_footprint
    ros_type: nav_msgs/msg/Odometry
    rate: 30
  dmu:                          # OpenCR IMU: attitude, angular velocity, linear acceleration
    topic: /imu
    frame_id: imu_link
    ros_type: sensor_msgs/msg/Imu
    rate: 200
    mount: {x: -0.032, z: 0.078}
    components: [ax, ay, az, roll, pitch, yaw, roll_rate, pitch_rate, yaw_rate]
  camera:                       # Raspberry Pi camera v2 on the top plate, 62.2 degrees across
    topic: /camera/image_raw/compressed
    frame_id: camera_link
    ros_type: sensor_msgs/msg/CompressedImage
    rate: 10
    mount: {x: 0.03, z: 0.20}
    width: 320
    height: 240
    hfov_deg: 62.2
    encoding: jpeg
    jpeg_quality: 90
