# expect: unknown key 'state_spaces'
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
state_spaces: {max_events: 2}
