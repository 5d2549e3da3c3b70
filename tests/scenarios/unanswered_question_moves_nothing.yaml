name: two big bolts 4 cm apart, the operator never answers which, nothing moves
seed: 3
operator:
  hand: right
  pointing: exact
  answers: false
world:
  objects:
    - {id: bb1, class: big_bolt, at: [0.38, 0.30]}
    - {id: bb2, class: big_bolt, at: [0.42, 0.30]}
script:
  - {at: 0.0, say: "pick"}
  - {at: 0.5, point: [0.40, 0.30], for: 2.0, meant: bb2}
until: 40.0
expect:
  - {said: "The left or the right big bolt?"}
  - {said: "I am not sure which big bolt you mean, so I do nothing"}
  - {no_skill: pick}
  - {holding: null}
