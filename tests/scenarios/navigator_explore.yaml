# Without a target the navigator explores, following walls on its left: it maps most of the maze
# (85 % of its walls in five minutes) without touching one.
name: navigator-explore
spec: ../../specs/navigator.yaml
world: ../../worlds/maze.yaml
duration: 300
expect:
  - contacts: {max: 0}
  - distance: {min: 3000}
  - walls_mapped: {min: 0.6}
