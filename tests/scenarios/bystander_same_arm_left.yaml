name: a bystander points at another object with the same arm, at the same time (left hand)
seed: 3
operator: {hand: left, pointing: exact}
bystanders:
  - position: [0.75, 0.95]      # beside the operator's place, outside nobody's view
    hand: left
    script:
      - {at: 0.4, point: sb4, for: 3.0}
script:
  - {at: 0.0, say: "pick"}
  - {at: 0.5, point: bb1, for: 2.5}
  - {at: 6.0, say: "place"}
  - {at: 6.5, point: left_area, for: 2.5}
until: 14.0
expect:
  - {skill: pick, target: bb1}
  - {skill: place, area: left_area}
  - {object: bb1, in_area: left_area}
  - {object: sb4, in_area: null}
  - {said: "Picked the big bolt."}
