name: infrared
description: |
  Obstacles from the infrared sensors (report section 3.5).
  Distances per sensor from the robot's constant ir_calibration: Lin d = a + b r,
  Exp d = a e^(b r). A sensor sees an obstacle when its distance is below ir_max_dist;
  a distance at or beyond it means nothing is there (a disabled sensor, such as
  --ir-3-lin-a 100 --ir-3-lin-b 0, always reads 100 mm). Points are (x, y) mm in the
  robot's frame (x forward, y to the left) or in the map frame of odometry's position.
use: [odometry]
functions:
  ir_distance: \c, r -> if c.kind == Lin then c.a + c.b * float(r) else c.a * exp(c.b * float(r))
  ir_point: |
    \s, d -> (robot_radius * cos(s.position) + d * cos(s.direction),
              robot_radius * sin(s.position) + d * sin(s.direction))
  to_map: \(x, y, a), (px, py) -> (x + px * cos(a) - py * sin(a), y + px * sin(a) + py * cos(a))
signals:
  obstacle_distances:
    lift: map(\(c, r) -> ir_distance(c, r), zip(ir_calibration, infrared))
    doc: mm from each sensor to what it sees, unfiltered (d0..d7); ir_max_dist or more is nothing
  local_obstacles:
    lift: "map(\\(s, d) -> if d < ir_max_dist then Just(ir_point(s, d)) else Nothing, zip(ir_sensors, obstacle_distances))"
    doc: per sensor, Just its obstacle in the robot's frame (x forward, y left, mm), or Nothing
  current_obstacles:
    sample: "map(\\m -> to_map(position, with_default((0.0, 0.0), m)), filter(is_just, local_obstacles))"
    on: position
    doc: the obstacles seen now, in the map frame (mm); once per sensor reading, with its position
