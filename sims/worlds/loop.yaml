# A corridor loop round a block of rooms (centre lines x in [0, 10], y in [0, 7], 2.4 m wide):
# the route goes once round, anticlockwise, and ends where it started. A red panel at the
# north-east corner and a window along the west side tell the four sides apart. North is +y.
name: loop
description: once round a block of rooms, ending where it started
indoor: true
wall_height: 2.7
floor_colour: [126, 118, 106]
ceiling_colour: [228, 228, 222]
lighting: day
start: round_the_block

places:
  start: [5.0, 0.0]
  corner_se: [10.0, 0.0]
  corner_ne: [10.0, 7.0]
  corner_nw: [0.0, 7.0]
  corner_sw: [0.0, 0.0]

walls:
  - label: outer south wall
    points: [[-1.2, -1.2], [11.2, -1.2]]
    openings:
      - {at: 3.0, width: 0.9, closed: true}
      - {at: 9.0, width: 0.9, closed: true}
  - label: outer east wall
    points: [[11.2, -1.2], [11.2, 6.0]]
    openings:
      - {at: 3.6, width: 1.0}
  - label: red panel, north-east corner
    points: [[11.2, 6.0], [11.2, 8.2], [9.0, 8.2]]
    material: red_panel
  - label: outer north wall
    points: [[9.0, 8.2], [-1.2, 8.2]]
    openings:
      - {at: 5.0, width: 0.9, closed: true}
  - label: outer west wall, south of the windows
    points: [[-1.2, -1.2], [-1.2, 1.0]]
  - label: outer west wall, north of the windows
    points: [[-1.2, 6.0], [-1.2, 8.2]]
  - label: block of rooms
    points: [[1.2, 1.2], [8.8, 1.2], [8.8, 5.8], [1.2, 5.8], [1.2, 1.2]]
    openings:
      - {at: 2.5, width: 1.0}
      - {at: 6.0, width: 0.9, closed: true}
      - {at: 9.9, width: 1.0}
      - {at: 14.0, width: 0.9, closed: true}
      - {at: 19.0, width: 1.0}
  - {label: partition, points: [[5.0, 1.2], [5.0, 5.8]]}
  - label: room east of the loop
    points: [[11.2, 1.0], [14.0, 1.0], [14.0, 5.0], [11.2, 5.0]]

windows:
  - label: windows along the west side
    points: [[-1.2, 1.0], [-1.2, 6.0]]

lightings:
  day: {tint: [1.0, 1.0, 1.0], brightness: 1.0, glare: 0.05, sunlight: 0.4, sun_azimuth_deg: 180}
  evening: {tint: [1.06, 0.95, 0.78], brightness: 0.62, glare: 0.0, sunlight: 0.05}

routes:
  round_the_block:
    description: east, then four left turns round the block, back to the start
    waypoints: [start, corner_se, corner_ne, corner_nw, corner_sw, start]
    turns: [left, left, left, left]
