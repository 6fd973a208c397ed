# A corridor that opens on its left into a wide hall; the place to turn into the hall is marked
# only by a blue panel on the corridor's far (right-hand) wall. Before it, a side corridor opens
# on the same side, as wide as a door frame and as bare as the hall's mouth: it must not be
# taken. North is +y; the corridor runs east along y = 0, 2.4 m wide.
name: panel
description: a left turn into an open hall marked only by a blue panel, a side corridor before it
indoor: true
wall_height: 2.7
floor_colour: [128, 120, 108]
ceiling_colour: [228, 228, 222]
lighting: day
start: into_hall

places:
  start: [0.0, 0.0]
  side_corridor: [8.0, 8.0]
  hall_mouth: [17.0, 0.0]
  hall: [17.0, 9.0]

walls:
  - label: corridor, north wall before the side corridor
    points: [[-1.5, 1.2], [7.2, 1.2]]
    openings:
      - {at: 3.0, width: 0.9, closed: true}
  - label: side corridor
    points: [[7.2, 1.2], [7.2, 10.0], [8.8, 10.0], [8.8, 1.2]]
  - label: corridor, north wall after the side corridor, then the hall's west wall
    points: [[8.8, 1.2], [14.0, 1.2], [14.0, 14.0]]
    openings:
      - {at: 2.6, width: 0.9, closed: true}
  - label: corridor, south wall before the panel
    points: [[-1.5, -1.2], [15.5, -1.2]]
    openings:
      - {at: 4.5, width: 0.9, closed: true}
      - {at: 10.5, width: 0.9, closed: true}
  - label: the panel, across from the turn
    points: [[15.5, -1.2], [18.5, -1.2]]
    material: blue_panel
  - label: hall, south, east and north walls
    points: [[18.5, -1.2], [26.0, -1.2], [26.0, 14.0], [14.0, 14.0]]
    openings:
      - {at: 14.0, width: 0.9, closed: true}
      - {at: 27.0, width: 0.9, closed: true}
  - label: start end
    points: [[-1.5, -1.2], [-1.5, 1.2]]

lightings:
  day: {tint: [1.0, 1.0, 1.0], brightness: 1.0, glare: 0.05, sunlight: 0.3}
  evening: {tint: [1.06, 0.95, 0.78], brightness: 0.62, glare: 0.0, sunlight: 0.05}

routes:
  into_hall:
    description: east past the side corridor, turn left into the hall at the blue panel
    waypoints: [start, hall_mouth, hall]
    turns: [left]
