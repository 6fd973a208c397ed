# Held out (a U-turn at a dead end): out along the south half of a 4.4 m corridor heading west,
# a U-turn to the right at a closed end, back along the north half. See README.md.
name: culdesac
description: a right-hand U-turn at the closed end of a 4.4 m corridor
indoor: true
wall_height: 2.8
floor_colour: [118, 110, 100]
ceiling_colour: [224, 222, 216]
lighting: day
start: u_turn

places:
  start: [0.0, -1.1]
  turn_out: [-17.0, -1.1]
  turn_back: [-17.0, 1.1]
  back: [-3.0, 1.1]

walls:
  - label: north wall
    points: [[1.5, 2.2], [-19.0, 2.2]]
    openings:
      - {at: 4.0, width: 0.9, closed: true}
      - {at: 8.5, width: 1.0}
      - {at: 13.0, width: 1.0}
      - {at: 17.5, width: 0.9, closed: true}
  - label: south wall
    points: [[1.5, -2.2], [-19.0, -2.2]]
    openings:
      - {at: 6.0, width: 1.0}
      - {at: 11.0, width: 0.9, closed: true}
      - {at: 16.0, width: 1.0}
  - {label: the closed end, points: [[-19.0, 2.2], [-19.0, -2.2]], material: door}
  - {label: start end, points: [[1.5, 2.2], [1.5, -2.2]]}
  - label: rooms north
    points: [[-4.0, 2.2], [-4.0, 6.5], [-15.0, 6.5], [-15.0, 2.2]]
  - label: rooms south
    points: [[-2.0, -2.2], [-2.0, -6.0], [-19.0, -6.0], [-19.0, -2.2]]
  - {label: partition, points: [[-10.0, -2.2], [-10.0, -6.0]]}

lightings:
  day: {brightness: 1.05, glare: 0.1, sunlight: 0.2}

routes:
  u_turn:
    description: west along the south half, U-turn right at the closed end, back east
    waypoints: [start, turn_out, turn_back, back]
    turns: [right, right]
