name: one big bolt, the pointing 9 cm beside it, "no" to "The big bolt?" moves nothing and is not asked again
seed: 1
operator:
  hand: right
  pointing: exact
world:
  objects:
    - {id: bb1, class: big_bolt, at: [0.40, 0.30]}
script:
  - {at: 0.0, say: "pick"}
  - {at: 0.5, point: [0.31, 0.30], for: 4.0}
  - {at: 6.0, say: "no"}
until: 30.0
expect:
  - {said: "The big bolt?"}
  - {said: "All right, I do nothing."}
  - {no_skill: pick}
  - {holding: null}
