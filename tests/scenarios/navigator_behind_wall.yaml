# The report's demonstration (4.3.4): the target is just behind a wall the navigator has
# not seen. Its first path runs straight up through it; it replans and takes the long
# way round the maze (20 cells), still planning as it discovers each wall on the way.
name: navigator-behind-wall
spec: ../../specs/navigator.yaml
world: ../../worlds/maze.yaml
duration: 130
inputs:
  - {t: 1, input: mouse.click, value: [300, 0]}
expect:
  - reach: {point: [300, 0], within: 20, by: 125, frame: map}
  - contacts: {max: 0}
