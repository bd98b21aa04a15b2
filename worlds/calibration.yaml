# The IR calibrator's world (specs/ir_calibration.yaml, scarab calibrate): a long wall
# in front of one robot. The wall's face is at x = 300; the robot faces it with its two
# front sensors (13 degrees off its nose, 34.1 mm ahead of its centre) 5 mm from it,
# the spec's default start distance, and has 200 mm free behind it.
name: calibration
arena: {width: 400, height: 400, walls: false}
seed: 4
walls:
  - segment: [[301, 0], [301, 400]]
    thickness: 2
robots:
  - start: {x: 260.9, y: 200, heading: 0}
