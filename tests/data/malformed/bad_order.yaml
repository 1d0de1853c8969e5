# expect: state_space.order: must be one of aggregated, sequence
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
state_space: {order: random}
