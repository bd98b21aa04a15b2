# Two robots in an empty 1 m x 1 m arena, facing each other: for multi-robot specs.
name: duo
arena: {width: 1000, height: 1000}
seed: 4
robots:
  - name: west
    start: {x: 250, y: 500, heading: 0}
  - name: east
    start: {x: 750, y: 500, heading: 180}
