name: no detections
seed: 10
operator: {hand: right, pointing: exact}
world:
  objects: []
script:
- {at: 0.0, say: pick}
- at: 0.5
  point: [0.3, 0.3]
  for: 2.0
until: 5.0
expect:
- {said: No object seen.}
- {no_skill: pick}
- {holding: null}
