# Held out (a turn marked only by a visual cue): a corridor heading north opens on its right
# into an atrium; the place to turn is marked only by a yellow panel on the left-hand wall.
# A side corridor opens on the right before it and must not be taken. See README.md.
name: atrium
description: a right turn into an atrium marked only by a yellow panel, a side corridor before it
indoor: true
wall_height: 3.2
floor_colour: [132, 126, 116]
ceiling_colour: [230, 228, 222]
lighting: day
start: into_atrium

places:
  start: [0.0, 0.0]
  side_corridor: [9.0, 6.0]
  atrium_mouth: [0.0, 14.0]
  atrium: [10.0, 14.0]

walls:
  - label: right-hand wall before the side corridor
    points: [[1.3, -1.5], [1.3, 5.1]]
    openings:
      - {at: 2.5, width: 0.9, closed: true}
  - label: side corridor
    points: [[1.3, 5.1], [11.0, 5.1], [11.0, 6.9], [1.3, 6.9]]
  - label: right-hand wall after the side corridor, then the atrium's south wall
    points: [[1.3, 6.9], [1.3, 11.0], [15.0, 11.0]]
  - label: left-hand wall before the panel
    points: [[-1.3, -1.5], [-1.3, 12.5]]
    openings:
      - {at: 4.0, width: 0.9, closed: true}
      - {at: 10.0, width: 0.9, closed: true}
  - label: the panel, across from the turn
    points: [[-1.3, 12.5], [-1.3, 15.5]]
    colour: [222, 190, 36]
  - label: atrium, west, north and east walls
    points: [[-1.3, 15.5], [-1.3, 20.0], [15.0, 20.0], [15.0, 11.0]]
    openings:
      - {at: 10.0, width: 0.9, closed: true}
  - {label: start end, points: [[-1.3, -1.5], [1.3, -1.5]]}

lightings:
  day: {brightness: 1.0, glare: 0.05, sunlight: 0.4, sun_azimuth_deg: 30}

routes:
  into_atrium:
    description: north past the side corridor, turn right into the atrium at the yellow panel
    waypoints: [start, atrium_mouth, atrium]
    turns: [right]
