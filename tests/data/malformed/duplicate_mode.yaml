# expect: duplicate mode name 'failed'
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}, {name: failed, rate: 2.0e-3}]
