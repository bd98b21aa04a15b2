name: simple-wanderer
description: |
  Wander and avoid obstacles with three infrared sensors (report 5.3.1, after
  PyroRobotics' SimpleWander): left = IR 0, right = IR 5, front = the nearer of IR 2, 3.
params:
  near: 300            # a reading above this means an obstacle is close
signals:
  left_near: infrared[0] > near
  right_near: infrared[5] > near
  front_near: max(infrared[2], infrared[3]) > near
outputs:
  motors: |
    if left_near and right_near then {left: -2, right: 2}
    else if right_near then {left: -2, right: 2}
    else if left_near then {left: 2, right: -2}
    else if front_near then {left: -2, right: 2}
    else {left: 2, right: 2}
