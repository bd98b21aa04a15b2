# A click at 1 s asks for a cell five moves away whose straight way is cut by walls the
# navigator has not seen: it drives the plan, replans on what it sees, and gets there.
name: navigator-maze
spec: ../../specs/navigator.yaml
world: ../../worlds/maze.yaml
duration: 180
inputs:
  - {t: 1, input: mouse.click, value: [450, -300]}
expect:
  - reach: {point: [450, -300], within: 20, by: 40, frame: map}
  - near: {point: [450, -300], within: 20, frame: map}          # and it stays there
  - signal: {name: path, changes: {min: 3}}
  - contacts: {max: 0}
