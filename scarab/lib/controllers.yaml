name: controllers
description: |
  Driving by the keyboard (report 4.1): manual_control from the w, a, s and d keys, and
  with_manual_control, which the space key switches between them and an automatic controller.
params:
  speed: 3             # speed units (8 mm/s each) for a full key
inputs:
  auto: "{left: Int, right: Int}"
signals:
  manual_control:
    lift: "{left: speed * keys.wasd.x + speed * keys.wasd.y, right: speed * keys.wasd.y - speed * keys.wasd.x}"
    doc: w and s drive forward and back, a and d spin left and right; w with a turns about the left wheel
  manual_active:
    fold: keys.space
    init: "False"
    step: if keys.space then not manual_active else manual_active
    doc: each press of space switches manual control on or off (off at the start)
  with_manual_control:
    lift: if manual_active then manual_control else auto
    doc: the keys' wheel speeds while manual control is on, else the automatic controller's
