name: pointing off the table first
seed: 9
operator: {hand: right, pointing: exact}
script:
- {at: 0.0, say: pick}
- at: 0.5
  point: [0.95, 0.3]
  for: 2.0
- {at: 3.0, point: bb2, for: 2.0}
until: 10.0
expect:
- {skill: pick, target: bb2}
- {holding: bb2}
