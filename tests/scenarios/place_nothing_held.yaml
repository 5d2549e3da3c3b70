name: place with nothing held picks first
seed: 6
operator: {hand: right, pointing: exact}
script:
- {at: 0.0, say: place}
- {at: 0.5, point: sb1, for: 2.0}
- {at: 6.5, point: right_area, for: 2.0}
until: 13.0
expect:
- {said: "I am not holding anything. Picking first."}
- {skill: pick, target: sb1}
- {skill: place, area: right_area}
- {object: sb1, in_area: right_area}
- {holding: null}
