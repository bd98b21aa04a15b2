name: two-wanderers
description: Two robots in one program, each avoiding walls and each other (report 3.9).
robots: [west, east]
params:
  near: 300
functions:
  avoid: |
    \ir -> if max(ir[2], ir[3]) > near or ir[0] > near then {left: 2, right: -2}
           else if ir[5] > near then {left: -2, right: 2}
           else {left: 3, right: 3}
outputs:
  west.motors: avoid(west.infrared)
  east.motors: avoid(east.infrared)
