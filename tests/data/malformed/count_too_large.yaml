# expect: may have up to 1e+08 states
markovsys: 1
name: t
components:
  - name: a
    count: 100000000
    modes: [{name: failed, rate: 1.0e-3}]
