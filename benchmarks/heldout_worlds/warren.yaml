# Held out (a 1 m maze for the TurtleBot 3, robot turtlebot3): 8 x 6 cells of 1 m; the route
# goes east along the north row, turns right at a T junction, south past a side opening, turns
# left and east (9 m). See README.md.
name: warren
description: a maze of 1 m corridors for the TurtleBot (right, then left)
indoor: true
wall_height: 0.35
floor_colour: [150, 140, 126]
ceiling_colour: [232, 232, 228]
lighting: day
start: right_left

places:
  start: [0.5, 5.5]
  junction: [4.5, 5.5]
  bend: [4.5, 2.5]
  goal: [6.5, 2.5]

walls:
  - {label: outer wall, points: [[0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [0.0, 6.0], [0.0, 0.0]]}
  - {points: [[2.0, 1.0], [4.0, 1.0]]}
  - {points: [[5.0, 1.0], [7.0, 1.0]]}
  - {points: [[2.0, 2.0], [3.0, 2.0]]}
  - {points: [[4.0, 2.0], [7.0, 2.0]]}
  - {points: [[0.0, 3.0], [1.0, 3.0]]}
  - {points: [[2.0, 3.0], [3.0, 3.0]]}
  - {points: [[5.0, 3.0], [8.0, 3.0]]}
  - {points: [[1.0, 4.0], [2.0, 4.0]]}
  - {points: [[3.0, 4.0], [4.0, 4.0]]}
  - {points: [[5.0, 4.0], [8.0, 4.0]]}
  - {points: [[0.0, 5.0], [2.0, 5.0]]}
  - {points: [[3.0, 5.0], [4.0, 5.0]]}
  - {points: [[5.0, 5.0], [7.0, 5.0]]}
  - {points: [[1.0, 1.0], [1.0, 3.0]]}
  - {points: [[2.0, 0.0], [2.0, 1.0]]}
  - {points: [[2.0, 2.0], [2.0, 3.0]]}
  - {points: [[2.0, 4.0], [2.0, 5.0]]}
  - {points: [[3.0, 0.0], [3.0, 1.0]]}
  - {points: [[3.0, 2.0], [3.0, 4.0]]}
  - {points: [[4.0, 0.0], [4.0, 5.0]]}
  - {points: [[5.0, 4.0], [5.0, 5.0]]}
  - {points: [[6.0, 1.0], [6.0, 2.0]]}
  - {points: [[6.0, 4.0], [6.0, 5.0]]}
  - {points: [[7.0, 1.0], [7.0, 2.0]]}
  - {points: [[7.0, 3.0], [7.0, 4.0]]}

lightings:
  day: {brightness: 0.9, glare: 0.0, sunlight: 0.1}

routes:
  right_left:
    description: east to the T junction, turn right, south, turn left at the bend, east (9 m)
    waypoints: [start, junction, bend, goal]
    turns: [right, left]
