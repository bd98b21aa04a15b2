name: explorer2
description: |
  Explore by following walls on the left (report 4.2.2, the second attempt): as
  explorer, but the side distance is measured on the local obstacle map, from the
  heading line: the average of |y| of the points sensors 0 and 1 see (robot frame).
  A wall parallel to the heading gives both the same value, so the robot keeps to it
  instead of turning in where sensor 1 looks past a corner (report figure 4.3).
use: [odometry, infrared, map]
params:
  critical_front: 20.0   # mm from the front sensors, as explorer
  critical_side: 45.0    # mm from the heading line, the report's thresholds
  perfect_side: 55.0
  far_side: 70.0
  speed: 3               # speed units (8 mm/s each)
signals:
  side:
    lift: "map(\\(_, y) -> abs(y), map(\\m -> with_default((0.0, 0.0), m), filter(is_just, take(2, local_obstacles))))"
    doc: the distances of what sensors 0 and 1 see from the heading line
  left: if side == [] then far_side + 1.0 else sum(side) / float(len(side))
  front:
    lift: min(obstacle_distances[1:5])
    doc: the nearest obstacle ahead, of sensors 1 to 4 (the report averages 2 and 3, which lets a corner between them through)
  action: |
    if front <= critical_front or left <= critical_side then SpinRight
    else if left <= perfect_side then VeerRight
    else if left <= far_side then VeerLeft
    else Forward
outputs:
  motors: |
    if action == SpinRight then {left: speed, right: -speed}
    else if action == VeerRight then {left: 2 * speed, right: speed}
    else if action == VeerLeft then {left: speed, right: 2 * speed}
    else {left: speed, right: speed}
