name: with-manual
description: |
  A wall-avoiding wanderer that the keyboard can take over (report 4.1): space switches
  manual control on (the w, a, s and d keys drive) and off again (the wanderer drives).
params:
  near: 300            # a front reading above this turns away
use:
  - module: with_manual_control
    params: {speed: 3}
    inputs: {auto: wander}
signals:
  wander: |
    if max(infrared[1:5]) > near then
      (if infrared[0] + infrared[1] > infrared[4] + infrared[5] then {left: 3, right: -3}
       else {left: -3, right: 3})
    else {left: 4, right: 4}
outputs:
  motors: with_manual_control
