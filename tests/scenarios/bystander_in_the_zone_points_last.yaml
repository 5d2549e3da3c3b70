name: a bystander inside the operator zone points after the operator, at another object; only the operator selects
seed: 4
operator: {hand: right, pointing: exact}
bystanders:
  - position: [0.80, 0.95]      # 0.41 m from the operator's place: inside the 0.5 m zone
    hand: right
    script:
      - {at: 2.0, point: sb4, for: 6.0}     # begins after the operator, goes on after them
script:
  - {at: 0.0, say: "pick"}
  - {at: 0.5, point: bb1, for: 2.5}
  - {at: 7.0, say: "place"}
  - {at: 7.5, point: left_area, for: 2.5}
until: 16.0
expect:
  - {skill: pick, target: bb1}
  - {skill: place, area: left_area}
  - {object: bb1, in_area: left_area}
  - {object: sb4, in_area: null}
