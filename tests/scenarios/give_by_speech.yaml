name: give by speech alone
seed: 7
operator: {hand: left, pointing: exact}
script:
- {at: 0.0, say: could you give me the screwdriver please}
until: 10.0
expect:
- {skill: give, target: sd1}
- {holding: null}
- {no_skill: pick}
