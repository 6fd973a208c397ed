# The office floor (sims/worlds/office.yaml): two blocks of rooms with a corridor all round
# and one between them. Six places, all mid-corridor; eight routes, all anticlockwise round
# the outside, and two through the middle corridor: an outer loop of six routes and two
# inner loops of three. Each route taught by the joystick operator (5 trials, `ima teach --from
# PLACE --to PLACE`, then `ima learn`).
ima_network: 1
name: office-joystick
description: the office floor, taught by the joystick operator
places:
  lab: the south corridor, west block, outside the lab
  library: the south corridor, east block, outside the library
  kitchen: the east corridor, outside the kitchen
  printer: the north corridor, east block, by the printer
  elevator: the north corridor, west block, by the elevator
  mailroom: the west corridor, outside the mailroom
routes:
  - {from: lab, to: library, model: office/joystick/lab_to_library}
  - {from: library, to: kitchen, model: office/joystick/library_to_kitchen}
  - {from: kitchen, to: printer, model: office/joystick/kitchen_to_printer}
  - {from: printer, to: elevator, model: office/joystick/printer_to_elevator}
  - {from: elevator, to: mailroom, model: office/joystick/elevator_to_mailroom}
  - {from: mailroom, to: lab, model: office/joystick/mailroom_to_lab}
  - {from: lab, to: elevator, model: office/joystick/lab_to_elevator}
  - {from: printer, to: library, model: office/joystick/printer_to_library}
