# Four 600 mm x 500 mm rooms joined by 160 mm doors; the robot starts in the bottom-left
# room. Interior walls are 10 mm thick; each door is a gap in a polyline.
name: rooms
arena: {width: 1200, height: 1000, thickness: 10}
seed: 4
walls:
  # vertical wall x = 600: doors at y 170..330 (bottom) and 670..830 (top)
  - polyline: [[600, 0], [600, 170]]
    thickness: 10
  - polyline: [[600, 330], [600, 670]]
    thickness: 10
  - polyline: [[600, 830], [600, 1000]]
    thickness: 10
  # horizontal wall y = 500: doors at x 220..380 (left) and 820..980 (right)
  - polyline: [[0, 500], [220, 500]]
    thickness: 10
  - polyline: [[380, 500], [820, 500]]
    thickness: 10
  - polyline: [[980, 500], [1200, 500]]
    thickness: 10
lights:
  - at: [1000, 850]
robots:
  - start: {x: 300, y: 250, heading: 0}
