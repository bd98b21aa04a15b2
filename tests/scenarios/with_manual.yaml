# The wanderer drives forward (32 mm/s); space at 3 s hands over to the keys, which hold
# still, then turn a quarter to the right; space at 9 s gives it back to the wanderer.
name: with-manual
spec: ../../specs/with_manual.yaml
world: ../../worlds/empty.yaml
duration: 12
inputs:
  - {t: 3, input: keys.space, value: true}
  - {t: 3.1, input: keys.space, value: false}
  - {t: 6, input: keys.wasd, value: {x: 1, y: 0}}
  - {t: 7.75, input: keys.wasd, value: {x: 0, y: 0}}
  - {t: 9, input: keys.space, value: true}
  - {t: 9.1, input: keys.space, value: false}
expect:
  - near: {point: [96, 0], within: 5, at: 3, frame: map}
  - near: {point: [96, 0], within: 5, at: 6, frame: map}
  - near: {point: [96, -96], within: 10, frame: map}
  - signal: {name: manual_active, changes: {min: 2, max: 2}}
  - contacts: {max: 0}
