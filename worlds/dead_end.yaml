# A narrow dead end like the report's Figure 5.1: a 120 mm wide, 350 mm deep corridor
# off an open arena. In it both side sensors (IR 0 and 5) see a wall at about 25 mm, so
# SimpleWander spins one way, then the other, and never gets out.
name: dead_end
arena: {width: 1000, height: 800}
seed: 5
walls:
  - polyline: [[440, 800], [440, 450]]   # left side of the corridor
    thickness: 10
  - polyline: [[560, 800], [560, 450]]   # right side
    thickness: 10
robots:
  - start: {x: 500, y: 560, heading: 90}
