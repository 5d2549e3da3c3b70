# The paper's flow as the evaluation's P4 runs it (app/evaluation/protocols.py adds its
# detector errors, grasp failures and pointing error); P4 counts the skill expectations.
name: "P4: T3 give from clutter, left hand"
seed: 3
operator: {hand: left, pointing: exact}
world:
  objects:
  - id: bb1
    class: big_bolt
    at: [0.3, 0.3]
  - id: bb2
    class: big_bolt
    at: [0.38, 0.34]
  - id: bb3
    class: big_bolt
    at: [0.46, 0.28]
  - id: bb4
    class: big_bolt
    at: [0.52, 0.36]
  - id: sb1
    class: small_bolt
    at: [0.32, 0.2]
  - id: sb2
    class: small_bolt
    at: [0.4, 0.24]
  - id: sb3
    class: small_bolt
    at: [0.48, 0.18]
  - id: sb4
    class: small_bolt
    at: [0.56, 0.25]
  - id: sd1
    class: screwdriver
    at: [0.42, 0.12]
script:
- {at: 0.0, say: give}
- {at: 0.5, point: bb4, for: 2.0}
- {at: 10.0, say: give}
- {at: 10.5, point: sb3, for: 2.0}
- {at: 20.0, say: give}
- {at: 20.5, point: bb2, for: 2.0}
- {at: 30.0, say: give me the screwdriver}
until: 40.0
expect:
- {skill: give, target: bb4}
- {skill: give, target: sb3}
- {skill: give, target: bb2}
- {skill: give, target: sd1}
- {holding: null}
- {no_skill: pick}
