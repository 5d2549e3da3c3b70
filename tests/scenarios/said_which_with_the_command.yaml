name: two big bolts 4 cm apart, "pick the left big bolt" while pointing between them, nothing asked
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
  - {at: 0.0, say: "pick the left big bolt"}
  - {at: 0.5, point: [0.40, 0.30], for: 3.0, meant: bb2}   # the operator's left: the higher x
until: 10.0
expect:
  - {skill: pick, target: bb2}
  - {holding: bb2}
