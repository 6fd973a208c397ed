# A 4 m wide corridor that ends in a blank wall: the route goes out along its south half, makes
# a U-turn at the dead end (two left turns 2 m apart) and comes back along its north half, so
# both lanes see the same walls and doors from opposite sides. North is +y.
name: deadend
description: a U-turn at a dead end, out along one half of a 4 m corridor and back the other
indoor: true
wall_height: 2.7
floor_colour: [122, 118, 110]
ceiling_colour: [226, 226, 220]
lighting: day
start: u_turn

places:
  start: [0.0, -1.0]
  turn_out: [14.0, -1.0]
  turn_back: [14.0, 1.0]
  back: [1.5, 1.0]

walls:
  - label: north wall
    points: [[-1.5, 2.0], [16.0, 2.0]]
    openings:
      - {at: 5.5, width: 1.0}                # room N1
      - {at: 10.5, width: 0.9, closed: true}
      - {at: 14.0, width: 1.0}               # room N2
  - label: south wall
    points: [[-1.5, -2.0], [16.0, -2.0]]
    openings:
      - {at: 3.5, width: 0.9, closed: true}
      - {at: 7.5, width: 1.0}                # room S1
      - {at: 12.5, width: 0.9, closed: true}
  - label: the dead end
    points: [[16.0, -2.0], [16.0, 2.0]]
    material: concrete
  - label: start end
    points: [[-1.5, -2.0], [-1.5, 2.0]]
  - label: rooms north
    points: [[2.0, 2.0], [2.0, 6.0], [16.0, 6.0], [16.0, 2.0]]
  - {label: partition, points: [[9.0, 2.0], [9.0, 6.0]]}
  - label: room south
    points: [[4.0, -2.0], [4.0, -6.0], [11.0, -6.0], [11.0, -2.0]]

lightings:
  day: {tint: [1.0, 1.0, 1.0], brightness: 1.0, glare: 0.05, sunlight: 0.3}
  evening: {tint: [1.06, 0.95, 0.78], brightness: 0.62, glare: 0.0, sunlight: 0.05}

routes:
  u_turn:
    description: out along the south half, U-turn at the dead end, back along the north half
    waypoints: [start, turn_out, turn_back, back]
    turns: [left, left]
