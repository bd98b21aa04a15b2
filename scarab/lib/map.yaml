name: map
description: |
  The global obstacle map (report sections 3.5 and 3.7): every obstacle point seen so
  far, in the map frame, after the points of the map file (the robot constant
  saved_map, empty without --map or --mapro). `scarab run --map FILE` saves it to FILE.
use: [infrared]
signals:
  obstacles:
    fold: current_obstacles
    init: points_of(saved_map)
    step: points_add(obstacles, current_obstacles)
    doc: all obstacle points so far (Points), the map file's first
