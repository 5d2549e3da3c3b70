name: one big bolt, the pointing 9 cm beside it, the cell asks "The big bolt?" and the operator says yes (the simulated one answers what they meant), the pick follows
seed: 1
operator:
  hand: right
  pointing: exact
world:
  objects:
    - {id: bb1, class: big_bolt, at: [0.40, 0.30]}
script:
  - {at: 0.0, say: "pick"}
  - {at: 0.5, point: [0.31, 0.30], for: 4.0, meant: bb1}   # one candidate against pointing at nothing
until: 15.0
expect:
  - {said: "The big bolt?"}
  - {skill: pick, target: bb1}
  - {holding: bb1}
