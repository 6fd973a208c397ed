# Third floor of Featheringill Hall (thesis Chapter VIII, Figure 46), simplified.
# A corridor loop around a core of rooms, centre lines x in [0, 40], y in [0, 25], 2.4 m wide.
# North is +y. Corner "300" is the north-west corner (0, 25): a stub runs west to room 300 and
# its walls carry red panels; the west corridor widens into an elevator lobby (x from -2.0)
# between the stub and the alcove, which opens off it at y = 18, and across from the lobby the
# corner room of the core is an open lounge (x 1.2-5.2, y 19.8-23.8) off both corridors.
# Corner "341" is the north-east corner (40, 25): the north wall there is one big window and
# a passage runs east towards the next building. Doors along the corridors open onto rooms.
name: fgh3
description: Featheringill Hall, third floor (four corners; routes 1-4 of the thesis)
indoor: true
wall_height: 2.7
floor_colour: [128, 118, 104]
ceiling_colour: [228, 228, 222]
lighting: day
start: route1

places:
  outside_302: [8.0, 25.0]
  outside_300: [-5.0, 25.0]
  elevator_area: [0.0, 18.0]
  corner_300: [0.0, 25.0]
  outside_341: [32.0, 25.0]
  outside_343: [40.0, 15.5]
  corner_341: [40.0, 25.0]
  passage: [46.0, 25.0]

walls:
  # --- outer corridor walls -------------------------------------------------------------
  - label: north wall, rooms 300-341
    points: [[-7.0, 26.2], [36.0, 26.2]]
    openings:
      - {at: 2.0, width: 1.0}                # room 300
      - {at: 9.0, width: 0.9, closed: true}
      - {at: 15.0, width: 1.0}               # room 302
      - {at: 21.0, width: 1.0}
      - {at: 27.0, width: 0.9, closed: true}
      - {at: 33.0, width: 1.0}
      - {at: 39.0, width: 1.0}               # room 341
  - label: west stub, south side
    points: [[-2.0, 23.8], [-7.0, 23.8]]
    material: red_panel
  - label: west stub, end
    points: [[-7.0, 23.8], [-7.0, 26.2]]
    material: red_panel
  - label: west wall above the elevators
    points: [[-2.0, 23.8], [-2.0, 19.5], [-3.2, 19.5]]
  - label: elevator doors
    points: [[-3.2, 19.5], [-3.2, 16.5]]
    material: elevator_steel
  - label: west wall below the elevators
    points: [[-3.2, 16.5], [-1.2, 16.5], [-1.2, -1.2]]
    openings:
      - {at: 6.5, width: 1.0}
      - {at: 12.5, width: 1.0}
  - label: south wall
    points: [[-1.2, -1.2], [41.2, -1.2]]
    openings:
      - {at: 8.0, width: 0.9, closed: true}
      - {at: 20.0, width: 0.9, closed: true}
      - {at: 32.0, width: 0.9, closed: true}
  - label: east wall, rooms 343-349
    points: [[41.2, -1.2], [41.2, 23.8], [48.0, 23.8]]
    openings:
      - {at: 7.2, width: 1.0}
      - {at: 13.2, width: 0.9, closed: true}
      - {at: 19.7, width: 1.0}               # room 343
  - label: passage end, doors to the next building
    points: [[48.0, 23.8], [48.0, 26.2]]
    material: door
  # --- the core: inner corridor walls -----------------------------------------------------
  - label: inner north wall
    points: [[5.2, 23.8], [38.8, 23.8]]
    openings:
      - {at: 2.8, width: 1.0}
      - {at: 8.8, width: 1.0}
      - {at: 14.8, width: 0.9, closed: true}
      - {at: 20.8, width: 1.0}
      - {at: 26.8, width: 0.9, closed: true}
      - {at: 31.3, width: 1.0}
  - label: inner west wall
    points: [[1.2, 1.2], [1.2, 19.8]]
    openings:
      - {at: 3.8, width: 1.0}
      - {at: 9.8, width: 1.0}
      - {at: 15.8, width: 1.0}
  - label: inner east wall
    points: [[38.8, 1.2], [38.8, 23.8]]
    openings:
      - {at: 3.8, width: 1.0}
      - {at: 9.8, width: 0.9, closed: true}
      - {at: 15.8, width: 1.0}
  - label: inner south wall
    points: [[1.2, 1.2], [38.8, 1.2]]
    material: brick
  # --- rooms behind the doors -------------------------------------------------------------
  - label: north rooms, back
    points: [[-7.0, 26.2], [-7.0, 30.2], [36.0, 30.2], [36.0, 26.2]]
  - {label: partition, points: [[-1.0, 26.2], [-1.0, 30.2]]}
  - {label: partition, points: [[5.0, 26.2], [5.0, 30.2]]}
  - {label: partition, points: [[11.0, 26.2], [11.0, 30.2]]}
  - {label: partition, points: [[17.0, 26.2], [17.0, 30.2]]}
  - {label: partition, points: [[23.0, 26.2], [23.0, 30.2]]}
  - {label: partition, points: [[29.0, 26.2], [29.0, 30.2]]}
  - label: core rooms, back
    points: [[5.2, 1.2], [5.2, 19.8], [34.8, 19.8], [34.8, 1.2]]
  - {label: partition, points: [[5.2, 19.8], [5.2, 23.8]]}
  - {label: partition, points: [[11.0, 19.8], [11.0, 23.8]]}
  - {label: partition, points: [[17.0, 19.8], [17.0, 23.8]]}
  - {label: partition, points: [[23.0, 19.8], [23.0, 23.8]]}
  - {label: partition, points: [[29.0, 19.8], [29.0, 23.8]]}
  - {label: partition, points: [[34.8, 19.8], [34.8, 23.8]]}
  - {label: partition, points: [[1.2, 19.8], [5.2, 19.8]]}
  - {label: partition, points: [[1.2, 8.0], [5.2, 8.0]]}
  - {label: partition, points: [[1.2, 14.0], [5.2, 14.0]]}
  - {label: partition, points: [[34.8, 8.0], [38.8, 8.0]]}
  - {label: partition, points: [[34.8, 14.0], [38.8, 14.0]]}
  - {label: partition, points: [[34.8, 19.8], [38.8, 19.8]]}
  - label: west rooms, back
    points: [[-3.2, 16.5], [-5.2, 16.5], [-5.2, -1.2], [-1.2, -1.2]]
  - {label: partition, points: [[-1.2, 9.0], [-5.2, 9.0]]}
  - label: east rooms, back
    points: [[41.2, 23.8], [45.2, 23.8], [45.2, -1.2], [41.2, -1.2]]
  - {label: partition, points: [[41.2, 3.0], [45.2, 3.0]]}
  - {label: partition, points: [[41.2, 9.0], [45.2, 9.0]]}
  - {label: partition, points: [[41.2, 15.0], [45.2, 15.0]]}

windows:
  - label: the big windows at the corner at 341
    points: [[36.0, 26.2], [48.0, 26.2]]

anomalies:
  - {at: [-2.6, 18.0], radius: 5.0, deflection_deg: 55.0}   # elevator motors and shafts
  - {at: [3.0, 25.0], radius: 2.5, deflection_deg: 25.0}    # a power line in the ceiling
  - {at: [40.0, 21.0], radius: 3.0, deflection_deg: -20.0}  # steel in the window frame

lightings:
  day: {tint: [1.0, 1.0, 1.0], brightness: 1.0, glare: 0.05, sunlight: 0.35, sun_azimuth_deg: 90}
  evening: {tint: [1.06, 0.95, 0.78], brightness: 0.62, glare: 0.0, sunlight: 0.05, sun_azimuth_deg: 160}
  sunny: {tint: [1.04, 1.0, 0.94], brightness: 1.12, glare: 0.45, sunlight: 0.95, sun_azimuth_deg: 70}

people:
  - {path: [[5.0, 0.0], [35.0, 0.0]], speed: 0.8, colour: [150, 40, 40]}
  - {path: [[40.0, 2.0], [40.0, 10.0]], speed: 0.6, colour: [40, 60, 120]}

routes:
  route1:
    description: from outside room 302, turn left, to the elevator area
    waypoints: [outside_302, corner_300, elevator_area]
    turns: [left]
  route2:
    description: from the elevator area, turn left, to outside room 300
    waypoints: [elevator_area, corner_300, outside_300]
    turns: [left]
  route3:
    description: from outside room 343, turn right, to the passage
    waypoints: [outside_343, corner_341, passage]
    turns: [right]
  route4:
    description: from outside room 341, turn right, to outside room 343
    waypoints: [outside_341, corner_341, outside_343]
    turns: [right]
