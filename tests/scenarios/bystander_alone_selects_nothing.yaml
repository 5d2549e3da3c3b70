name: only a bystander points; nothing is selected and the selection times out
seed: 4
operator: {hand: right, pointing: exact}
bystanders:
  - position: [0.80, 0.95]
    hand: right
    script:
      - {at: 0.5, point: bb2, for: 25.0}
script:
  - {at: 0.0, say: "pick"}
until: 26.0
expect:
  - {no_skill: pick}
  - {said: "Sorry, that failed: no selection within 20 seconds."}
