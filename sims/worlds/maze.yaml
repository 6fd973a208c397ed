# A maze of 1 m corridors on a 7 x 5 grid of 1 m cells, for the TurtleBot 3 (robot
# turtlebot3; Scooter, 0.7 m wide, does not fit). The route starts in the south-west cell
# heading east, turns left at a T junction (the corridor goes on east to more of the maze),
# goes north past a side opening on its right, turns right at a blind corner and goes east.
# Side passages and dead ends open off it. North is +y; cell (i, j) has its centre at
# (i + 0.5, j + 0.5).
name: maze
description: a maze of 1 m corridors for the TurtleBot (left, then right)
indoor: true
wall_height: 0.4
floor_colour: [140, 132, 120]
ceiling_colour: [230, 230, 226]
lighting: day
start: left_right

places:
  start: [0.5, 0.5]
  junction: [3.5, 0.5]
  bend: [3.5, 3.5]
  goal: [5.0, 3.5]

walls:
  - {label: outer wall, points: [[0.0, 0.0], [7.0, 0.0], [7.0, 5.0], [0.0, 5.0], [0.0, 0.0]]}
  - {points: [[0.0, 1.0], [1.0, 1.0]]}
  - {points: [[2.0, 1.0], [3.0, 1.0]]}
  - {points: [[4.0, 1.0], [6.0, 1.0]]}
  - {points: [[4.0, 2.0], [5.0, 2.0]]}
  - {points: [[0.0, 3.0], [1.0, 3.0]]}
  - {points: [[4.0, 3.0], [7.0, 3.0]]}
  - {points: [[3.0, 4.0], [6.0, 4.0]]}
  - {points: [[1.0, 1.0], [1.0, 2.0]]}
  - {points: [[1.0, 3.0], [1.0, 4.0]]}
  - {points: [[2.0, 1.0], [2.0, 4.0]]}
  - {points: [[3.0, 1.0], [3.0, 5.0]]}
  - {points: [[4.0, 2.0], [4.0, 3.0]]}
  - {points: [[5.0, 1.0], [5.0, 2.0]]}
  - {points: [[6.0, 2.0], [6.0, 3.0]]}

lightings:
  day: {tint: [1.0, 1.0, 1.0], brightness: 1.0, glare: 0.0, sunlight: 0.2}
  dim: {tint: [1.04, 0.97, 0.86], brightness: 0.6, glare: 0.0, sunlight: 0.0}

routes:
  left_right:
    description: east to the T junction, turn left, north, turn right at the bend, east (7.5 m)
    waypoints: [start, junction, bend, goal]
    turns: [left, right]
