name: "an object in a far corner is out of the arm's reach: said, and nothing moves"
seed: 3
operator: {hand: left, pointing: exact}
world:
  objects:
    - {id: a, class: big_bolt, at: [0.03, 0.57]}      # 0.85 m from the robot's base
    - {id: b, class: screwdriver, at: [0.77, 0.03]}
script:
  - {at: 0.0, point: a, for: 3.0}
  - {at: 0.5, say: "pick it up please"}
until: 8.0
expect:
  - {skill: pick, target: a, succeeded: false}
  - {said: "The big bolt is out of my reach."}
  - {holding: null}
  - {no_skill: give}
