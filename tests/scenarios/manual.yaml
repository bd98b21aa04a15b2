# Scripted keys drive the robot: w forward 5 s (120 mm), d a quarter turn to the right,
# w forward 3 s (72 mm), s back 1 s (24 mm).
name: manual
spec: ../../specs/manual.yaml
world: ../../worlds/empty.yaml
duration: 15
inputs:
  - {t: 1, input: keys.wasd, value: {x: 0, y: 1}}
  - {t: 6, input: keys.wasd, value: {x: 0, y: 0}}
  - {t: 7, input: keys.wasd, value: {x: 1, y: 0}}
  - {t: 8.75, input: keys.wasd, value: {x: 0, y: 0}}
  - {t: 9, input: keys.wasd, value: {x: 0, y: 1}}
  - {t: 12, input: keys.wasd, value: {x: 0, y: 0}}
  - {t: 13, input: keys.wasd, value: {x: 0, y: -1}}
  - {t: 14, input: keys.wasd, value: {x: 0, y: 0}}
expect:
  - near: {point: [120, 0], within: 5, at: 6.5, frame: map}
  - near: {point: [120, -72], within: 10, at: 12.5, frame: map}
  - near: {point: [120, -48], within: 10, frame: map}
  - contacts: {max: 0}
