# Three turns (right, left, right) through corridors of four widths, 1.8 to 3.2 m, with doors
# on every wall, some open onto rooms, some closed, some onto open space. North is +y.
# Corridor A runs east along y = 0 (2.4 m wide), B south along x = 10 (1.8 m), C east along
# y = -8 (3.2 m), D south along x = 20 (2.0 m) to a closed end at y = -15.5.
name: threeturn
description: three turns (right, left, right), corridors 1.8-3.2 m wide, doors everywhere
indoor: true
wall_height: 2.7
floor_colour: [124, 116, 106]
ceiling_colour: [226, 226, 220]
lighting: day
start: three_turns

places:
  start: [0.0, 0.0]
  corner_ab: [10.0, 0.0]
  corner_bc: [10.0, -8.0]
  corner_cd: [20.0, -8.0]
  end: [20.0, -14.0]

walls:
  - label: left-hand wall (north of A, east of B, north of C, east of D)
    points: [[-1.5, 1.2], [10.9, 1.2], [10.9, -6.4], [21.0, -6.4], [21.0, -15.5]]
    openings:
      - {at: 3.0, width: 1.0}                # room A1
      - {at: 8.0, width: 1.0}                # room A2
      - {at: 11.0, width: 0.9, closed: true}
      - {at: 15.0, width: 1.0}               # room B1
      - {at: 18.0, width: 0.9, closed: true}
      - {at: 23.0, width: 0.9, closed: true}
      - {at: 26.5, width: 1.0}               # open space behind
      - {at: 33.0, width: 1.0}               # open space behind
      - {at: 36.0, width: 0.9, closed: true}
  - label: right-hand wall (south of A, west of B, south of C, west of D)
    points: [[-1.5, -1.2], [9.1, -1.2], [9.1, -9.6], [19.0, -9.6], [19.0, -15.5]]
    openings:
      - {at: 4.0, width: 1.0}                # room under A
      - {at: 8.0, width: 0.9, closed: true}
      - {at: 13.5, width: 1.0}               # the same room, from B
      - {at: 16.5, width: 0.9, closed: true}
      - {at: 22.0, width: 1.0}               # room C1
      - {at: 26.0, width: 1.0}               # room C2
      - {at: 30.5, width: 0.9, closed: true}
  - label: start end wall
    points: [[-1.5, -1.2], [-1.5, 1.2]]
  - label: closed end of D
    points: [[19.0, -15.5], [21.0, -15.5]]
    material: door
  # --- rooms behind the doors ---------------------------------------------------------------
  - label: rooms north of A
    points: [[-1.5, 1.2], [-1.5, 5.0], [10.9, 5.0], [10.9, 1.2]]
  - {label: partition, points: [[4.5, 1.2], [4.5, 5.0]]}
  - label: room south of A and west of B
    points: [[-1.5, -1.2], [-1.5, -5.0], [9.1, -5.0]]
  - label: room east of B
    points: [[10.9, 0.0], [15.0, 0.0], [15.0, -6.4]]
  - label: rooms south of C
    points: [[9.1, -9.6], [9.1, -13.0], [19.0, -13.0]]
  - {label: partition, points: [[14.0, -9.6], [14.0, -13.0]]}

lightings:
  day: {tint: [1.0, 1.0, 1.0], brightness: 1.0, glare: 0.05, sunlight: 0.3}
  evening: {tint: [1.06, 0.95, 0.78], brightness: 0.62, glare: 0.0, sunlight: 0.05}

routes:
  three_turns:
    description: east, turn right, south, turn left, east, turn right, south to the closed end
    waypoints: [start, corner_ab, corner_bc, corner_cd, end]
    turns: [right, left, right]
