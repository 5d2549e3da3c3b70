name: two big bolts 4 cm apart, the pointing between them, the cell asks which
seed: 3
operator:
  hand: right
  pointing: exact
world:
  objects:
    - {id: bb1, class: big_bolt, at: [0.38, 0.30]}
    - {id: bb2, class: big_bolt, at: [0.42, 0.30]}
script:
  - {at: 0.0, say: "pick"}
  - {at: 0.5, point: [0.405, 0.30], for: 3.0, meant: bb2}   # 2.5 cm from bb1, 1.5 cm from bb2
until: 15.0
expect:
  - {said: "The left or the right big bolt?"}
  - {skill: pick, target: bb2}
  - {holding: bb2}
