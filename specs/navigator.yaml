name: navigator
description: |
  The report's Navigator (4.3): while it has no target it explores, following walls on
  its left; a click on the map sets a target and Enter clears it. It drives there on a
  path planned with A* on the navigation mesh, off the tick, replanned when new
  obstacles change the mesh (at most once per update_interval).
use: [infrared, navigation]
params:
  critical_front: 20     # mm, the report's wall-following thresholds (4.2.1)
  critical_side: 15      # the report's 10 let a wall's end brush the robot's left flank
  perfect_side: 20
  far_side: 40
  explore_speed: 3
  seek: 1                # with no wall on the left, it bends left to find one
signals:
  left_mm: (obstacle_distances[0] + obstacle_distances[1]) / 2.0
  front_mm: (obstacle_distances[2] + obstacle_distances[3]) / 2.0
  explore:
    lift: |
      let v = explore_speed
      in if front_mm <= critical_front or min(obstacle_distances[0:2]) <= critical_side then {left: v, right: -v}
         else if min(obstacle_distances[4:6]) <= critical_side then {left: -v, right: v}
         else if left_mm <= perfect_side then {left: 2 * v, right: v}
         else if left_mm <= far_side then {left: v, right: 2 * v}
         else {left: v, right: v + seek}
    doc: |
      wall following on the left (report 4.2.1), while there is no target; the nearer of
      sensors 0 and 1 (not their average) and of 4 and 5 guard the sides, and with no wall
      in reach it bends left to find one instead of circling the open floor
outputs:
  motors: if is_just(target) then navigate else explore
