# The office floor (sims/worlds/office.yaml): two blocks of rooms with a corridor all round
# and one between them. Six places, all mid-corridor; eight routes, all anticlockwise round
# the outside, and two through the middle corridor: an outer loop of six routes and two
# inner loops of three. Each route taught by the careful operator (5 trials, `ima teach --from
# PLACE --to PLACE`, then `ima learn`).
ima_network: 1
name: office
description: the office floor, taught by the careful operator
places:
  lab: the south corridor, west block, outside the lab
  library: the south corridor, east block, outside the library
  kitchen: the east corridor, outside the kitchen
  printer: the north corridor, east block, by the printer
  elevator: the north corridor, west block, by the elevator
  mailroom: the west corridor, outside the mailroom
routes:
  - {from: lab, to: library, model: office/careful/lab_to_library}
  - {from: library, to: kitchen, model: office/careful/library_to_kitchen}
  - {from: kitchen, to: printer, model: office/careful/kitchen_to_printer}
  - {from: printer, to: elevator, model: office/careful/printer_to_elevator}
  - {from: elevator, to: mailroom, model: office/careful/elevator_to_mailroom}
  - {from: mailroom, to: lab, model: office/careful/mailroom_to_lab}
  - {from: lab, to: elevator, model: office/careful/lab_to_elevator}
  - {from: printer, to: library, model: office/careful/printer_to_library}
