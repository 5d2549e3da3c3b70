name: stop during the pick
seed: 5
operator: {hand: right, pointing: exact}
script:
- {at: 0.0, say: pick}
- {at: 0.5, point: bb1, for: 2.0}
- {at: 3.0, say: 'stop, stop!'}
until: 10.0
expect:
- {skill: pick, target: bb1, succeeded: false}
- {said: "Stop received. Task aborted."}
- {holding: null}
- {object: bb1, in_area: null}
