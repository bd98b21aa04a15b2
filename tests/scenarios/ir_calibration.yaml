# The IR calibrator (report 4.4): facing the wall 5 mm away, it backs away in a straight
# line, records a pair every 300 ms, and stops after 100 mm. The fit of its pairs, within
# 10 % of the simulator's response model, is tests/test_calibrate.py's.
name: ir-calibration
spec: ../../specs/ir_calibration.yaml
world: ../../worlds/calibration.yaml
duration: 20
expect:
  - near: {point: [160.9, 200], within: 3}      # 100 mm straight back, and stopped there
  - signal: {name: finished, final: true}
  - signal: {name: recorded, changes: {min: 40}}
  - contacts: {max: 0}
