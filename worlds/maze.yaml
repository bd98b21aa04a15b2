# A 6 x 6 maze of 150 mm cells: 10 mm walls, so corridors are 140 mm wide (two robot
# widths). The robot starts in the bottom-left cell facing up; the maze is a perfect one
# (every cell reachable, no loops).
name: maze
arena: {width: 900, height: 900, thickness: 10}
seed: 3
robots:
  - start: {x: 75, y: 75, heading: 90}
walls:
  - segment: [[0, 300], [150, 300]]
    thickness: 10
  - segment: [[150, 150], [300, 150]]
    thickness: 10
  - segment: [[150, 600], [300, 600]]
    thickness: 10
  - segment: [[150, 750], [300, 750]]
    thickness: 10
  - segment: [[300, 450], [450, 450]]
    thickness: 10
  - segment: [[300, 600], [450, 600]]
    thickness: 10
  - segment: [[300, 750], [450, 750]]
    thickness: 10
  - segment: [[450, 300], [600, 300]]
    thickness: 10
  - segment: [[450, 600], [600, 600]]
    thickness: 10
  - segment: [[600, 150], [750, 150]]
    thickness: 10
  - segment: [[600, 300], [750, 300]]
    thickness: 10
  - segment: [[600, 600], [750, 600]]
    thickness: 10
  - segment: [[600, 750], [750, 750]]
    thickness: 10
  - segment: [[750, 150], [900, 150]]
    thickness: 10
  - segment: [[750, 750], [900, 750]]
    thickness: 10
  - segment: [[150, 0], [150, 150]]
    thickness: 10
  - segment: [[150, 300], [150, 450]]
    thickness: 10
  - segment: [[150, 450], [150, 600]]
    thickness: 10
  - segment: [[300, 150], [300, 300]]
    thickness: 10
  - segment: [[300, 300], [300, 450]]
    thickness: 10
  - segment: [[450, 150], [450, 300]]
    thickness: 10
  - segment: [[450, 300], [450, 450]]
    thickness: 10
  - segment: [[450, 600], [450, 750]]
    thickness: 10
  - segment: [[600, 450], [600, 600]]
    thickness: 10
  - segment: [[750, 300], [750, 450]]
    thickness: 10
