# expect: components[0].modes[0].rate: expected number
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: fast}]
