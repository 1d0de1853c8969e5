# expect: markovsys: must be the integer 1, got 1.0
markovsys: 1.0
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
