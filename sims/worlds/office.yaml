# An office floor for a network of routes: two blocks of rooms side by side, a corridor all
# round them and a middle corridor between them, a figure-eight of corridors 2.4 m wide.
# Centre lines: the rectangle x in [0, 20], y in [0, 7], and the middle corridor x = 10.
# North is +y. Six places sit mid-corridor, so that every route starts and ends on a straight;
# the routes go anticlockwise: six round the outside, and two up and down the middle corridor
# that close the west and the east blocks into loops of three.
#
# Every stretch of corridor looks and sounds unlike the others, so that a robot put down
# anywhere can tell where it is:
#   south-west (lab):      closed doors every 3 m on the outer wall; the block's face is brick
#   south-east (library):  open doors every 3 m onto rooms; a closed door in the block's face
#   east (kitchen):        the kitchen opens off the outer wall, 2 m wide; the block is concrete
#   north-east (printer):  closed doors every 2 m on the outer wall; open doors into the block;
#                          a red panel at the corner with the east side
#   north-west (elevator): the elevators' steel doors; two open doors into the block
#   west (mailroom):       windows along the outer wall; the block's face is wood panelling
#   middle:                a blue panel on the east block, an open door into the west block
name: office
description: two blocks of rooms, a corridor round them and one between them (six places)
indoor: true
wall_height: 2.7
floor_colour: [124, 118, 108]
ceiling_colour: [228, 228, 222]
lighting: day
start: lab_to_library

places:
  lab: [5.0, 0.0]
  library: [15.0, 0.0]
  kitchen: [20.0, 3.5]
  printer: [15.0, 7.0]
  elevator: [5.0, 7.0]
  mailroom: [0.0, 3.5]
  corner_sw: [0.0, 0.0]
  junction_south: [10.0, 0.0]
  corner_se: [20.0, 0.0]
  corner_ne: [20.0, 7.0]
  junction_north: [10.0, 7.0]
  corner_nw: [0.0, 7.0]

walls:
  # --- outer walls ------------------------------------------------------------------------
  - label: south wall by the lab, closed doors every 3 m
    points: [[-1.2, -1.2], [10.0, -1.2]]
    openings:
      - {at: 2.7, width: 0.9, closed: true}
      - {at: 5.7, width: 0.9, closed: true}
      - {at: 8.7, width: 0.9, closed: true}
  - label: south wall by the library, open doors every 3 m
    points: [[10.0, -1.2], [21.2, -1.2]]
    openings:
      - {at: 2.5, width: 1.0}
      - {at: 5.5, width: 1.0}
      - {at: 8.5, width: 1.0}
  - label: east wall, the kitchen's opening
    points: [[21.2, -1.2], [21.2, 6.0]]
    openings:
      - {at: 4.7, width: 2.0}
  - label: red panel, north-east corner
    points: [[21.2, 6.0], [21.2, 8.2], [19.0, 8.2]]
    material: red_panel
  - label: north wall by the printer, closed doors every 2 m
    points: [[19.0, 8.2], [10.0, 8.2]]
    openings:
      - {at: 1.5, width: 0.9, closed: true}
      - {at: 3.5, width: 0.9, closed: true}
      - {at: 5.5, width: 0.9, closed: true}
      - {at: 7.5, width: 0.9, closed: true}
  - label: north wall east of the elevators
    points: [[10.0, 8.2], [6.2, 8.2]]
  - label: elevator doors
    points: [[6.2, 8.2], [3.8, 8.2]]
    material: elevator_steel
  - label: north wall west of the elevators
    points: [[3.8, 8.2], [-1.2, 8.2]]
  - label: west wall, north of the windows
    points: [[-1.2, 8.2], [-1.2, 6.2]]
  - label: west wall, south of the windows
    points: [[-1.2, 0.8], [-1.2, -1.2]]
  # --- the west block ---------------------------------------------------------------------
  - label: west block, south face (brick)
    points: [[1.2, 1.2], [8.8, 1.2]]
    material: brick
  - label: west block, east face on the middle corridor
    points: [[8.8, 1.2], [8.8, 5.8]]
    openings:
      - {at: 2.3, width: 1.0}
  - label: west block, north face, two open doors
    points: [[8.8, 5.8], [1.2, 5.8]]
    openings:
      - {at: 1.3, width: 1.0}
      - {at: 6.3, width: 1.0}
  - label: west block, west face (wood panelling)
    points: [[1.2, 5.8], [1.2, 1.2]]
    material: wood
  - {label: partition, points: [[5.0, 1.2], [5.0, 5.8]]}
  - {label: partition, points: [[5.0, 3.5], [8.8, 3.5]]}
  # --- the east block ---------------------------------------------------------------------
  - label: east block, south face, one closed door
    points: [[11.2, 1.2], [18.8, 1.2]]
    openings:
      - {at: 3.8, width: 0.9, closed: true}
  - label: east block, east face (concrete)
    points: [[18.8, 1.2], [18.8, 5.8]]
    material: concrete
  - label: east block, north face, open doors
    points: [[18.8, 5.8], [11.2, 5.8]]
    openings:
      - {at: 1.8, width: 1.0}
      - {at: 5.8, width: 1.0}
  - label: blue panel, east block on the middle corridor
    points: [[11.2, 5.8], [11.2, 1.2]]
    material: blue_panel
  - {label: partition, points: [[15.0, 1.2], [15.0, 5.8]]}
  - {label: partition, points: [[15.0, 3.5], [18.8, 3.5]]}
  # --- rooms behind the outer doors ------------------------------------------------------
  - label: rooms south of the library
    points: [[10.0, -1.2], [10.0, -4.4], [21.2, -4.4], [21.2, -1.2]]
  - {label: partition, points: [[14.0, -1.2], [14.0, -4.4]]}
  - {label: partition, points: [[17.0, -1.2], [17.0, -4.4]]}
  - label: the kitchen
    points: [[21.2, 1.6], [24.6, 1.6], [24.6, 5.4], [21.2, 5.4]]
    material: wood

windows:
  - label: windows along the west side, by the mailroom
    points: [[-1.2, 0.8], [-1.2, 6.2]]

lightings:
  day: {tint: [1.0, 1.0, 1.0], brightness: 1.0, glare: 0.05, sunlight: 0.4, sun_azimuth_deg: 270}
  evening: {tint: [1.06, 0.95, 0.78], brightness: 0.62, glare: 0.0, sunlight: 0.05}

routes:
  lab_to_library:
    description: east along the south corridor, straight through the junction
    waypoints: [lab, junction_south, library]
  library_to_kitchen:
    description: east, left at the south-east corner, north to the kitchen
    waypoints: [library, corner_se, kitchen]
    turns: [left]
  kitchen_to_printer:
    description: north, left at the red panel, west to the printer
    waypoints: [kitchen, corner_ne, printer]
    turns: [left]
  printer_to_elevator:
    description: west along the north corridor, straight through the junction
    waypoints: [printer, junction_north, elevator]
  elevator_to_mailroom:
    description: west, left at the north-west corner, south to the mailroom
    waypoints: [elevator, corner_nw, mailroom]
    turns: [left]
  mailroom_to_lab:
    description: south by the windows, left at the south-west corner, east to the lab
    waypoints: [mailroom, corner_sw, lab]
    turns: [left]
  lab_to_elevator:
    description: east, left up the middle corridor, left again, west to the elevators
    waypoints: [lab, junction_south, junction_north, elevator]
    turns: [left, left]
  printer_to_library:
    description: west, left down the middle corridor, left again, east to the library
    waypoints: [printer, junction_north, junction_south, library]
    turns: [left, left]
