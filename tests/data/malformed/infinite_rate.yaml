# expect: components[0].modes[0].rate: must be a finite number
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: .inf}]
