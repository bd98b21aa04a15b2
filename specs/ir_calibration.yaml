name: ir-calibration
description: |
  The IR calibrator (report 4.4). Put the robot with its front facing a wall, `start`
  mm from its two front sensors. It backs away slowly, and every 300 ms outputs a
  `pair`: the distance to the wall (`start` plus how far odometry says it went back)
  and the eight IR readings. After `travel` mm it stops and `done` fires.
  `scarab calibrate` runs it and fits the readings (docs/calibration.md).
use: [odometry]
params:
  start: 5.0       # mm from the front sensors to the wall at the start
  travel: 100.0    # mm to back away (report 4.4)
  speed: 1         # speed units backwards (8 mm/s)
signals:
  tick: {every: 300ms}
  backed: "let (x, y, _) = position in hypot(x, y)"
  arrived: backed >= travel
  reading: {sample: "{distance: start + backed, infrared: infrared}", on: tick}
  recorded: {keep_if: reading, when: not arrived}
  finished: {drop_repeats: arrived}
outputs:
  motors: "if arrived then {left: 0, right: 0} else {left: -speed, right: -speed}"
  pair: recorded
  done: finished
