name: stop before the pick
seed: 4
operator: {hand: right, pointing: exact}
script:
- {at: 0.0, say: pick}
- {at: 0.3, say: stop}
- {at: 1.0, point: bb1, for: 2.0}
until: 8.0
expect:
- {no_skill: pick}
- {said: "Stop received. Task aborted."}
- {holding: null}
- {object: bb1, in_area: null}
