name: with_manual_control
description: |
  An automatic controller that the keyboard can take over (report 4.1): the space key
  switches between the input auto and manual_control.
params:
  speed: 3             # speed units (8 mm/s each) for a full key
inputs:
  auto: "{left: Int, right: Int}"
use:
  - {module: manual_control, params: {speed: speed}}
signals:
  manual_active:
    fold: keys.space
    init: "False"
    step: if keys.space then not manual_active else manual_active
    doc: each press of space switches manual control on or off (off at the start)
  with_manual_control:
    lift: if manual_active then manual_control else auto
    doc: the keys' wheel speeds while manual control is on, else the automatic controller's
