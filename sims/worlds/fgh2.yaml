# Second floor of Featheringill Hall: laid out like the third floor, not identical.
# The loop is smaller (centre lines x in [0, 36], y in [0, 22]) and narrower (2.2 m); walls
# are a cooler paint, the floor darker, doors sit elsewhere, and the corner at 200 carries blue
# panels where the third floor has red; as upstairs, the west corridor widens into an elevator
# lobby and the corner room of the core is an open lounge (x 1.1-5.0, y 17.0-20.9). Route 1's
# counterpart runs from outside room 202, turns left at the north-west corner and ends in the
# elevator area on the west corridor.
name: fgh2
description: Featheringill Hall, second floor (route 1's counterpart)
indoor: true
wall_height: 2.6
floor_colour: [104, 100, 96]
ceiling_colour: [220, 224, 228]
lighting: day
start: route1

places:
  outside_202: [7.0, 22.0]
  outside_200: [-4.5, 22.0]
  corner_200: [0.0, 22.0]
  elevator_area: [0.0, 15.5]

walls:
  - label: north wall, rooms 200-233
    points: [[-6.5, 23.1], [36.0, 23.1]]
    colour: [190, 198, 204]
    openings:
      - {at: 2.0, width: 1.0}                # room 200
      - {at: 8.0, width: 0.9, closed: true}
      - {at: 13.5, width: 1.0}               # room 202
      - {at: 19.0, width: 0.9, closed: true}
      - {at: 24.0, width: 1.0}
      - {at: 31.0, width: 1.0}
      - {at: 38.0, width: 0.9, closed: true}
  - label: west stub
    points: [[-1.9, 20.9], [-6.5, 20.9], [-6.5, 23.1]]
    material: blue_panel
  - label: west wall above the elevators
    points: [[-1.9, 20.9], [-1.9, 17.0], [-3.0, 17.0]]
    colour: [190, 198, 204]
  - label: elevator doors
    points: [[-3.0, 17.0], [-3.0, 14.0]]
    material: elevator_steel
  - label: west wall below the elevators
    points: [[-3.0, 14.0], [-1.1, 14.0], [-1.1, -1.1], [37.1, -1.1], [37.1, 23.1], [36.0, 23.1]]
    colour: [190, 198, 204]
    openings:
      - {at: 7.0, width: 1.0}
      - {at: 30.0, width: 0.9, closed: true}
      - {at: 60.0, width: 1.0}
  - label: inner walls, round the core from the lounge's south-west corner
    points: [[1.1, 17.0], [1.1, 1.1], [34.9, 1.1], [34.9, 20.9], [5.0, 20.9], [5.0, 17.0]]
    colour: [190, 198, 204]
    openings:
      - {at: 60.9, width: 1.0}
      - {at: 67.9, width: 0.9, closed: true}
      - {at: 75.9, width: 1.0}
      - {at: 82.4, width: 1.0}
      - {at: 87.9, width: 1.0}
      - {at: 95.9, width: 1.0}
  - label: north rooms, back
    points: [[-6.5, 23.1], [-6.5, 27.0], [36.0, 27.0], [36.0, 23.1]]
  - {label: partition, points: [[-0.5, 23.1], [-0.5, 27.0]]}
  - {label: partition, points: [[10.5, 23.1], [10.5, 27.0]]}
  - {label: partition, points: [[21.5, 23.1], [21.5, 27.0]]}
  - {label: partition, points: [[28.0, 23.1], [28.0, 27.0]]}
  - label: core rooms, back
    points: [[1.1, 17.0], [34.9, 17.0]]
  - {label: partition, points: [[8.0, 17.0], [8.0, 20.9]]}
  - {label: partition, points: [[18.0, 17.0], [18.0, 20.9]]}
  - {label: partition, points: [[1.1, 9.0], [5.0, 9.0], [5.0, 17.0]]}
  - {label: partition, points: [[5.0, 1.1], [5.0, 9.0]]}

anomalies:
  - {at: [-2.4, 15.5], radius: 4.5, deflection_deg: 45.0}
  - {at: [2.5, 22.0], radius: 2.0, deflection_deg: 20.0}

lightings:
  day: {tint: [1.0, 1.0, 1.02], brightness: 0.95, glare: 0.05, sunlight: 0.3}
  evening: {tint: [1.06, 0.95, 0.8], brightness: 0.6, sunlight: 0.05}
  sunny: {tint: [1.03, 1.0, 0.95], brightness: 1.1, glare: 0.3, sunlight: 0.9}

people:
  - {path: [[4.0, 0.0], [30.0, 0.0]], speed: 0.9, colour: [60, 120, 60]}

routes:
  route1:
    description: from outside room 202, turn left, to the elevator area
    waypoints: [outside_202, corner_200, elevator_area]
    turns: [left]
