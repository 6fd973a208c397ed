# Held out (a three-turn route): left, right, left through corridors 2.0, 2.8, 1.9 and 3.0 m
# wide, heading north first, with doors on every wall. See README.md.
name: wings
description: three turns (left, right, left) through four wings of a building
indoor: true
wall_height: 3.0
floor_colour: [110, 112, 118]
ceiling_colour: [222, 224, 228]
lighting: day
start: three_turns

places:
  start: [0.0, 0.0]
  first: [0.0, 12.0]
  second: [-9.0, 12.0]
  third: [-9.0, 19.0]
  end: [-22.0, 19.0]

walls:
  - label: right-hand wall
    points: [[1.0, -1.5], [1.0, 13.4], [-7.6, 13.4], [-7.6, 20.5], [-24.0, 20.5]]
    openings:
      - {at: 2.5, width: 1.0}
      - {at: 5.5, width: 0.9, closed: true}
      - {at: 9.0, width: 1.0}
      - {at: 12.5, width: 0.9, closed: true}
      - {at: 17.0, width: 1.0}
      - {at: 20.5, width: 0.9, closed: true}
      - {at: 25.0, width: 1.0}
      - {at: 28.0, width: 1.0}
      - {at: 32.0, width: 0.9, closed: true}
      - {at: 36.0, width: 1.0}
  - label: left-hand wall
    points: [[-1.0, -1.5], [-1.0, 10.6], [-10.4, 10.6], [-10.4, 17.5], [-24.0, 17.5]]
    openings:
      - {at: 3.5, width: 0.9, closed: true}
      - {at: 7.0, width: 1.0}
      - {at: 15.0, width: 1.0}
      - {at: 18.0, width: 0.9, closed: true}
      - {at: 23.5, width: 1.0}
      - {at: 29.0, width: 0.9, closed: true}
      - {at: 33.5, width: 1.0}
  - {label: start end, points: [[-1.0, -1.5], [1.0, -1.5]]}
  - {label: far end, points: [[-24.0, 17.5], [-24.0, 20.5]], material: door}
  - label: rooms east
    points: [[1.0, 0.0], [5.0, 0.0], [5.0, 13.4]]
  - {label: partition, points: [[1.0, 7.0], [5.0, 7.0]]}
  - label: rooms west
    points: [[-1.0, 2.0], [-5.0, 2.0], [-5.0, 10.6]]
  - label: rooms north of the last wing
    points: [[-7.6, 20.5], [-7.6, 24.0], [-24.0, 24.0], [-24.0, 20.5]]
  - {label: partition, points: [[-15.0, 20.5], [-15.0, 24.0]]}

lightings:
  day: {brightness: 0.95, glare: 0.05, sunlight: 0.25, sun_azimuth_deg: 200}
  evening: {tint: [1.05, 0.94, 0.8], brightness: 0.6}

routes:
  three_turns:
    description: north, turn left, west, turn right, north, turn left, west to the far door
    waypoints: [start, first, second, third, end]
    turns: [left, right, left]
