# A click at 10 s sends the navigator round the corner of two walls it has not seen yet:
# its first path runs straight through them; it replans on what it sees and gets there.
name: navigator-maze
spec: ../../specs/navigator.yaml
world: ../../worlds/maze.yaml
duration: 120
inputs:
  - {t: 10, input: mouse.click, value: [150, -150]}
expect:
  - reach: {point: [150, -150], within: 30, frame: map}
  - contacts: {max: 0}
