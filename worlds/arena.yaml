# A 1.5 m x 1 m walled arena with boxes, a pillar, a wall and a lamp.
name: arena
arena: {width: 1500, height: 1000}
seed: 2
walls:
  - box: {center: [450, 300], size: [200, 120]}
  - box: {center: [1100, 650], size: [150, 150], angle: 30}
  - polygon: [[700, 800], [820, 760], [760, 880]]      # a triangular pillar
  - segment: [[1000, 0], [1000, 300]]                   # a wall from the bottom edge
    thickness: 10
lights:
  - at: [1300, 200]
    intensity: 1.0
robots:
  - start: {x: 200, y: 700, heading: 0}
