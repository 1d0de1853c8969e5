# expect: got both
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3, mtbf: 1000}]
