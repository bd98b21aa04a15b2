name: manual_control
description: Driving by the keyboard (report 4.1) - wheel speeds from the w, a, s and d keys.
params:
  speed: 3             # speed units (8 mm/s each) for a full key
signals:
  manual_control:
    lift: "{left: speed * keys.wasd.x + speed * keys.wasd.y, right: speed * keys.wasd.y - speed * keys.wasd.x}"
    doc: w and s drive forward and back, a and d spin left and right; w with a turns about the left wheel
