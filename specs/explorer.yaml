name: explorer
description: |
  Explore by following walls on the left (report 4.2.1, the first attempt): the side
  distance is the average of sensors 0 and 1, the front one the nearest of 1 to 4. Too
  near the front or the side: spin right; nearer than perfect: veer right; farther
  (but not far): veer left; no wall: forward (the veers: docs/sources.md, correction 6).
  Past the end of a wall sensor 1 reads far, the average too, and it veers into the
  end that sensor 0 still sees (report figure 4.3): explorer2 does not.
use: [odometry, infrared, map]
params:
  critical_front: 20.0   # mm, the report's thresholds
  critical_side: 10.0
  perfect_side: 20.0
  far_side: 40.0
  speed: 3               # speed units (8 mm/s each)
signals:
  left: (obstacle_distances[0] + obstacle_distances[1]) / 2.0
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
