# expect: components[0].count: must be >= 1
markovsys: 1
name: t
components:
  - name: a
    count: 0
    modes: [{name: failed, rate: 1.0e-3}]
