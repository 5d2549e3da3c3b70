# The paper's flow as the evaluation's P4 runs it (app/evaluation/protocols.py adds its
# detector errors, grasp failures and pointing error); P4 counts the skill expectations.
# The paper's T2: the operator names the group (with the command, or after the prompt) and points at the bolt.
name: "P4: T2 group first, right hand"
seed: 2
operator: {hand: right, pointing: exact}
world:
  objects:
  - id: bb1
    class: big_bolt
    at: [0.25, 0.3]
  - id: bb2
    class: big_bolt
    at: [0.35, 0.3]
  - id: bb3
    class: big_bolt
    at: [0.45, 0.3]
  - id: bb4
    class: big_bolt
    at: [0.55, 0.3]
  - id: sb1
    class: small_bolt
    at: [0.25, 0.18]
  - id: sb2
    class: small_bolt
    at: [0.35, 0.18]
  - id: sb3
    class: small_bolt
    at: [0.45, 0.18]
  - id: sb4
    class: small_bolt
    at: [0.55, 0.18]
  areas:
  - id: big_area
    center: [0.12, 0.47]
    size: [0.2, 0.2]
  - id: small_area
    center: [0.12, 0.15]
    size: [0.2, 0.2]
script:
- {at: 0.0, say: pick the big bolt}
- {at: 0.5, point: bb2, for: 2.0}
- {at: 7.0, say: place}
- {at: 7.5, point: big_area, for: 2.0}
- {at: 13.0, say: pick}
- {at: 13.3, say: small bolt}
- {at: 13.5, point: sb3, for: 2.0}
- {at: 20.0, say: place it in the small area}
until: 26.0
expect:
- {skill: pick, target: bb2}
- {skill: place, area: big_area}
- {skill: pick, target: sb3}
- {skill: place, area: small_area}
- {object: bb2, in_area: big_area}
- {object: sb3, in_area: small_area}
