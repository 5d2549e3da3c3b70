# The example of the scenario contract (tests/scenarios/README.md), as it stands there.
name: contract example
seed: 1
cell: config/cell.yaml
operator:
  hand: right
  pointing: {bias_m: 0.03, noise_m: 0.005}
world:
  objects:
    - {id: bb1, class: big_bolt, at: [0.20, 0.25]}
    - {id: sb1, class: small_bolt, at: [0.40, 0.25]}
  areas:
    - {id: left_area, center: [0.10, 0.50], size: [0.20, 0.20]}
script:
  - {at: 0.0, say: "pick"}
  - {at: 0.5, point: bb1, for: 2.0}
  - {at: 4.0, say: "place"}
  - {at: 4.5, point: left_area, for: 2.0}
bystanders:
  - position: [0.75, 0.95]
    hand: right
    script:
      - {at: 0.5, point: sb1, for: 2.0}
until: 20.0
expect:
  - {skill: pick, target: bb1}
  - {skill: place, area: left_area}
  - {no_skill: give}
  - {said: "bolt"}
  - {holding: null}
  - {object: bb1, in_area: left_area}
