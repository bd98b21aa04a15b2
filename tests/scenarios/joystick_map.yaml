# Scripted keys drive up the maze's first corridor, turn right and cross the next cell:
# the walls on the way are mapped, and nothing is touched.
name: joystick-map
spec: ../../specs/joystick_map.yaml
world: ../../worlds/maze.yaml
duration: 20
inputs:
  - {t: 0.5, input: keys.wasd, value: {x: 0, y: 1}}
  - {t: 6.5, input: keys.wasd, value: {x: 1, y: 0}}
  - {t: 8.25, input: keys.wasd, value: {x: 0, y: 0}}
  - {t: 8.5, input: keys.wasd, value: {x: 0, y: 1}}
  - {t: 15.5, input: keys.wasd, value: {x: 0, y: 0}}
expect:
  - near: {point: [144, -168], within: 15, frame: map}
  - walls_mapped: {min: 0.1}
  - contacts: {max: 0}
