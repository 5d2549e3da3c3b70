name: the operator points at a bolt hole (graspable false); the cell refuses and says why
seed: 5
operator: {hand: right, pointing: exact}
world:
  objects:
    - {id: hole1, class: bolt_hole, at: [0.30, 0.30]}
    - {id: bb1, class: big_bolt, at: [0.50, 0.30]}
script:
  - {at: 0.0, say: "pick"}
  - {at: 0.5, point: hole1, for: 2.5}
  - {at: 6.0, say: "give"}
  - {at: 6.5, point: hole1, for: 2.5}
until: 14.0
expect:
  - {no_skill: pick}
  - {no_skill: give}
  - {said: "I cannot pick the bolt hole."}
  - {holding: null}
