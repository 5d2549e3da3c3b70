name: unknown words
seed: 8
operator: {hand: right, pointing: exact}
script:
- {at: 0.0, say: 'hello robot, dance for me'}
- {at: 1.0, point: bb1, for: 2.0}
until: 5.0
expect:
- {said: "Sorry, I did not understand: hello robot, dance for me."}
- {no_skill: pick}
- {no_skill: give}
- {no_skill: place}
