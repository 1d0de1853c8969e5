# expect: markovsys: must be 1
markovsys: 2
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
