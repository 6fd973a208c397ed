# Outdoors, a gravel path through a park: east, turn right, south, turn left, east. A clipped
# hedge 1.6 m off the path's centre line runs along its left side, round the outside of the
# first turn, and along its right side after the second, with gaps where footpaths cross it.
# Trees throw shade on the path in three places; people walk across the path on the footpaths.
# Buildings stand a few metres off. North is +y.
name: park
description: outdoors, right then left along a hedge, sun and shade, people crossing the path
indoor: false
wall_height: 8.0
floor_colour: [86, 136, 60]     # lawn
lighting: sunny
start: hedge_path

places:
  start: [0.0, 0.0]
  first_turn: [16.0, 0.0]
  second_turn: [16.0, -12.0]
  fountain: [30.0, -12.0]

ground:
  areas:
    - {polygon: [[-2, -1.2], [17.2, -1.2], [17.2, 1.2], [-2, 1.2]], colour: [178, 164, 138]}
    - {polygon: [[14.8, -13.2], [17.2, -13.2], [17.2, 1.2], [14.8, 1.2]], colour: [178, 164, 138]}
    - {polygon: [[14.8, -13.2], [33, -13.2], [33, -10.8], [14.8, -10.8]], colour: [178, 164, 138]}
    - {polygon: [[9.4, -4.5], [10.6, -4.5], [10.6, 5], [9.4, 5]], colour: [150, 130, 100]}
    - {polygon: [[12, -8.6], [20, -8.6], [20, -7.4], [12, -7.4]], colour: [150, 130, 100]}
    - {polygon: [[20.9, -17], [22.1, -17], [22.1, -8], [20.9, -8]], colour: [150, 130, 100]}

walls:
  - label: hedge, left of the path and round the first turn
    points: [[-2.0, 1.6], [17.6, 1.6], [17.6, -6.0]]
    material: fabric
    colour: [52, 98, 44]
    height: 1.1
    openings:
      - {at: 12.0, width: 1.2}               # the footpath crossing at x = 10
  - label: hedge, right of the path after the second turn
    points: [[14.4, -13.6], [32.0, -13.6]]
    material: fabric
    colour: [52, 98, 44]
    height: 1.1
    openings:
      - {at: 7.1, width: 1.2}                # the footpath crossing at x = 21.5
  - label: library
    points: [[-6.0, -5.0], [8.0, -5.0], [8.0, -20.0], [-6.0, -20.0]]
    material: brick
  - label: pavilion
    points: [[20.0, 4.0], [34.0, 4.0], [34.0, -6.0], [20.0, -6.0], [20.0, 4.0]]
    material: concrete

posts:
  - {at: [4.0, -2.6], radius: 0.3, label: tree}
  - {at: [6.5, 3.2], radius: 0.35, label: tree}
  - {at: [12.0, -2.8], radius: 0.3, label: tree}
  - {at: [13.5, -9.5], radius: 0.35, label: tree}
  - {at: [19.5, -9.6], radius: 0.3, label: tree}
  - {at: [24.5, -9.8], radius: 0.3, label: tree}
  - {at: [28.5, -9.6], radius: 0.35, label: tree}
  - {at: [8.0, -1.8], radius: 0.1, material: metal, height: 4.0, label: lamp post}
  - {at: [14.2, -4.0], radius: 0.1, material: metal, height: 4.0, label: lamp post}
  - {at: [23.0, -10.3], radius: 0.1, material: metal, height: 4.0, label: lamp post}

boxes:
  - {at: [2.0, -2.2], size: [1.6, 0.5], height: 0.45, label: bench}
  - {at: [18.6, -2.0], size: [1.6, 0.5], angle_deg: 90, height: 0.45, label: bench}

light_zones:
  - {rect: [5.0, -1.6, 8.0, 1.6], brightness: 0.45}
  - {rect: [14.4, -7.0, 17.6, -4.0], brightness: 0.45}
  - {rect: [22.0, -13.6, 25.0, -10.4], brightness: 0.45}

lightings:
  sunny:
    {tint: [1.05, 1.0, 0.9], brightness: 1.1, glare: 0.3, sunlight: 0.9, sun_azimuth_deg: -30, sun_elevation_deg: 35}
  overcast:
    {tint: [0.95, 0.98, 1.04], brightness: 0.75, glare: 0.0, sunlight: 0.1, sky: [186, 189, 194]}

people:
  - {path: [[10.0, -4.5], [10.0, 5.0]], speed: 0.9, colour: [170, 50, 50]}
  - {path: [[12.0, -8.0], [19.6, -8.0]], speed: 0.8, colour: [40, 60, 140]}
  - {path: [[21.5, -17.0], [21.5, -8.0]], speed: 1.0, colour: [60, 120, 60]}

routes:
  hedge_path:
    description: east along the hedge, turn right, south, turn left, east to the fountain
    waypoints: [start, first_turn, second_turn, fountain]
    turns: [right, left]
