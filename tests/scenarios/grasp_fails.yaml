name: a failing grasp is said, not retried
seed: 11
operator: {hand: right, pointing: exact}
faults:
  grasp_fails: [bb1]
script:
- {at: 0.0, say: pick}
- {at: 0.5, point: bb1, for: 2.0}
- {at: 8.0, say: pick}
- {at: 8.5, point: bb2, for: 2.0}
until: 15.0
expect:
- {skill: pick, target: null, succeeded: false}
- {said: "Sorry, that failed: the grasp failed."}
- {skill: pick, target: bb2}
- {holding: bb2}
