# Tune the wanderer's `near` (the front reading that starts a turn) across the shipped
# worlds: two minutes in each, ten noise seeds, judged as its scenarios judge it.
# docs/sweeps.md walks through it.
name: wanderer-near
spec: ../specs/wanderer.yaml
params:
  near: {from: 100, to: 1000, step: 100}
worlds:
  - ../worlds/arena.yaml
  - ../worlds/maze.yaml
  - ../worlds/rooms.yaml
  - ../worlds/dead_end.yaml
seeds: 10
duration: 120
expect:
  - contacts: {max: 0}          # never touch a wall
  - distance: {min: 1000}       # and keep moving: 1 m in two minutes
