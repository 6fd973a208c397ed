# Held out (outdoors): a path heading south through a garden, turn left, east, turn right,
# south; a hedge on the path's right side, sun and shade, people crossing. See README.md.
name: garden
description: outdoors, left then right beside a hedge, sun and shade, people crossing
indoor: false
wall_height: 7.0
floor_colour: [92, 130, 64]
lighting: bright
start: garden_path

places:
  start: [0.0, 0.0]
  first_turn: [0.0, -14.0]
  second_turn: [11.0, -14.0]
  gate: [11.0, -26.0]

ground:
  areas:
    - {polygon: [[-1.1, 2], [1.1, 2], [1.1, -15.1], [-1.1, -15.1]], colour: [190, 180, 160]}
    - {polygon: [[-1.1, -12.9], [12.1, -12.9], [12.1, -15.1], [-1.1, -15.1]], colour: [190, 180, 160]}
    - {polygon: [[9.9, -12.9], [12.1, -12.9], [12.1, -28], [9.9, -28]], colour: [190, 180, 160]}

walls:
  - label: hedge, right of the path (west), round the first turn (south)
    points: [[-1.8, 2.0], [-1.8, -15.8], [6.0, -15.8]]
    material: fabric
    colour: [40, 88, 36]
    height: 1.3
    openings:
      - {at: 7.0, width: 1.2}
  - label: hedge, right of the path after the second turn (west of it)
    points: [[9.2, -17.5], [9.2, -28.0]]
    material: fabric
    colour: [40, 88, 36]
    height: 1.3
    openings:
      - {at: 4.5, width: 1.2}
  - label: greenhouse
    points: [[4.0, 2.0], [12.0, 2.0], [12.0, -9.0], [4.0, -9.0], [4.0, 2.0]]
    material: glass
  - label: garden wall
    points: [[-8.0, -32.0], [20.0, -32.0]]
    material: brick

posts:
  - {at: [2.6, -3.0], radius: 0.3, label: tree}
  - {at: [2.8, -10.0], radius: 0.35, label: tree}
  - {at: [5.0, -11.6], radius: 0.3, label: tree}
  - {at: [13.5, -18.0], radius: 0.3, label: tree}
  - {at: [13.0, -24.0], radius: 0.4, label: tree}
  - {at: [-1.3, -20.0], radius: 0.3, label: tree}
  - {at: [2.0, -6.5], radius: 0.1, material: metal, height: 3.5, label: lamp post}
  - {at: [12.8, -21.0], radius: 0.1, material: metal, height: 3.5, label: lamp post}

light_zones:
  - {rect: [-1.8, -5.0, 1.8, -2.0], brightness: 0.4}
  - {rect: [3.0, -15.8, 7.0, -12.0], brightness: 0.5}
  - {rect: [9.2, -24.5, 12.8, -21.5], brightness: 0.4}

lightings:
  bright:
    {tint: [1.06, 1.0, 0.88], brightness: 1.2, glare: 0.4, sunlight: 0.95, sun_azimuth_deg: 60, sun_elevation_deg: 45}
  dusk:
    {tint: [1.1, 0.9, 0.75], brightness: 0.6, glare: 0.1, sunlight: 0.3, sun_azimuth_deg: 250, sun_elevation_deg: 8}

people:
  - {path: [[-5.0, -7.0], [3.0, -7.0]], speed: 1.0, colour: [160, 60, 140]}
  - {path: [[6.5, -10.0], [6.5, -18.0]], speed: 0.8, colour: [200, 140, 40]}
  - {path: [[6.0, -22.0], [15.0, -22.0]], speed: 0.9, colour: [40, 40, 40]}

routes:
  garden_path:
    description: south along the hedge, turn left, east, turn right, south to the gate
    waypoints: [start, first_turn, second_turn, gate]
    turns: [left, right]
