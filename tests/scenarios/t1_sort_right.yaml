name: T1 sort, right hand
seed: 1
cell: config/cell.yaml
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
- {at: 0.0, say: pick}
- {at: 0.5, point: bb1, for: 2.0}
- {at: 7.0, say: place}
- {at: 7.5, point: big_area, for: 2.0}
- {at: 13.0, say: pick}
- {at: 13.5, point: sb1, for: 2.0}
- {at: 20.0, say: place}
- {at: 20.5, point: small_area, for: 2.0}
- {at: 26.0, say: pick}
- {at: 26.5, point: bb2, for: 2.0}
- {at: 33.0, say: place}
- {at: 33.5, point: big_area, for: 2.0}
- {at: 39.0, say: pick}
- {at: 39.5, point: sb2, for: 2.0}
- {at: 46.0, say: place}
- {at: 46.5, point: small_area, for: 2.0}
until: 52.0
expect:
- {skill: pick, target: bb1}
- {skill: place, area: big_area}
- {skill: pick, target: sb1}
- {skill: place, area: small_area}
- {skill: pick, target: bb2}
- {skill: place, area: big_area}
- {skill: pick, target: sb2}
- {skill: place, area: small_area}
- {object: bb1, in_area: big_area}
- {object: sb1, in_area: small_area}
- {object: bb2, in_area: big_area}
- {object: sb2, in_area: small_area}
- {holding: null}
- {no_skill: give}
