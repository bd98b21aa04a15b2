# An empty 1 m x 1 m arena: boundary walls, no obstacles, one robot in the middle.
name: empty
arena: {width: 1000, height: 1000}
seed: 1
robots:
  - start: {x: 500, y: 500, heading: 90}
