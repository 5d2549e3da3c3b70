name: "corner objects, point first, then say (the near corners; the far ones are out of reach)"
seed: 3
operator: {hand: left, pointing: exact}
world:
  objects:
    - {id: a, class: big_bolt, at: [0.05, 0.05]}   # the near corner: the far ones lie out of the arm's reach
    - {id: b, class: screwdriver, at: [0.77, 0.03]}
script:
  - {at: 0.0, point: a, for: 3.0}
  - {at: 0.5, say: "pick it up please"}
  - {at: 2.0, say: "give it to me"}
until: 15.0
expect:
  - {skill: pick, target: a}
  - {skill: give, target: a}
  - {holding: null}
  - {said: "Here is the big bolt."}
