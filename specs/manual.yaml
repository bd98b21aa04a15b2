name: manual
description: Drive the robot with the w, a, s and d keys (report 4.1).
use:
  - module: manual_control
    params: {speed: 3}
outputs:
  motors: manual_control
