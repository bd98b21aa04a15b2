name: navigation
description: |
  Driving to a clicked point over the obstacle map (report 3.8, 4.3.1-4.3.2): the
  navigation mesh, a path planned on it off the tick and replanned when the mesh
  changes, and local navigation towards the next square of the path.
use: [odometry, infrared, map]
params:
  fineness: 30.0         # mm: the side of a mesh square
  mesh_threshold: 3      # a square is blocked with more points than this within the robot radius
  penalty: 2.0           # squares added to a path for entering a square next to a blocked one
  update_interval: 1.0   # s: the mesh is looked at, and the path replanned if it changed, this often
  perfect: 0.15          # rad: a heading error below this drives straight on
  decent: 0.6            # rad: below this it turns while driving, above it spins
  arrive: 15.0           # mm: this near the target counts as arrived
  nav_speed: 3           # speed units (8 mm/s each)
  stop_while_planning: False   # the report's workaround (4.3.3): stand still while a path is computed
signals:
  enter_pressed: {keep_if: keys.enter, when: keys.enter}
  cleared: {fold: enter_pressed, init: Nothing, step: Nothing}
  clicked: Just(mouse.click)
  target:
    merge: [cleared, clicked]
    doc: Just the last click on the map (mm, map frame); Nothing at the start and after Enter
  mesh:
    fold: current_obstacles
    init: mesh_add_points(mesh_make(fineness, robot_radius, mesh_threshold), points_of(saved_map))
    step: mesh_add(mesh, current_obstacles)
    doc: the navigation mesh of every obstacle point (report 3.8.1), the map file's first
  look: {every: update_interval}
  blocked:
    sample: len(mesh_blocked_cells(mesh))
    on: look
    doc: how many squares are blocked, counted once per update_interval (they only grow)
  plan_for:
    drop_repeats: goal_and_walls
    doc: fires when the target or the blocked squares changed
  goal_and_walls: "if is_just(target) then (target, blocked) else (Nothing, 0)"
  path:
    async: |
      let (x, y, _) = position
      in if is_just(target) then mesh_path(mesh, penalty, (x, y), with_default((x, y), target)) else Nothing
    on: plan_for
    init: Nothing
    doc: Just (cost, squares) from the robot to the target, planned off the tick (report 4.3.1)
  planning: {pending: path}
  waypoint:
    lift: let (x, y, _) = position in next_target(mesh, path, (x, y))
    doc: the centre of the path's square after the one nearest the robot (report 4.3.1)
  aim:
    lift: |
      let (x, y, _) = position, (tx, ty) = with_default((x, y), target)
      in if is_just(waypoint) and hypot(tx - x, ty - y) < 2.0 * fineness then target else waypoint
    doc: where to head now, the target itself once it is nearer than two squares
  arrived: |
    let (x, y, _) = position, (tx, ty) = with_default((x, y), target)
    in is_just(target) and hypot(tx - x, ty - y) <= arrive
  action:
    lift: |
      let (x, y, a) = position,
          (wx, wy) = with_default((x, y), aim),
          e = wrap_angle(atan2(wy - y, wx - x) - a)
      in if arrived or not is_just(aim) or (stop_while_planning and planning) then Stop
         else if abs(e) < perfect then Forward
         else if abs(e) < decent then (if e > 0 then ForwardLeft else ForwardRight)
         else if e > 0 then SpinLeft else SpinRight
    doc: the report's local navigation (4.3.2), or Stop with nowhere to go
  navigate:
    lift: |
      let v = nav_speed
      in if action == Forward then {left: v, right: v}
         else if action == ForwardLeft then {left: v, right: 2 * v}
         else if action == ForwardRight then {left: 2 * v, right: v}
         else if action == SpinLeft then {left: -v, right: v}
         else if action == SpinRight then {left: v, right: -v}
         else {left: 0, right: 0}
    doc: the action's wheel speeds; ForwardLeft turns left while driving (docs/library.md)
