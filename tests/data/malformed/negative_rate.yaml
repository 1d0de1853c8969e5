# expect: components[1].modes[0].rate: must be > 0
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
  - name: b
    modes: [{name: failed, rate: -2.0e-3}]
