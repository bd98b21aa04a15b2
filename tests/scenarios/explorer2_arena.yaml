# The second wall follower in the obstacle arena: two thirds of its walls mapped in
# five minutes, without touching anything.
name: explorer2-arena
spec: ../../specs/explorer2.yaml
world: ../../worlds/arena.yaml
duration: 300
expect:
  - contacts: {max: 0}
  - walls_mapped: {min: 0.6}
