name: joystick-map
description: |
  Drive with the w, a, s and d keys while the obstacle map is built (report 5.3.3, after
  Pyro's JoystickMap): `--dashboard` shows the map as it grows, `--map FILE` keeps it.
use:
  - {module: manual_control, params: {speed: 3}}
  - map
outputs:
  motors: manual_control
