# expect: components[0].name: '1st' is not a valid name
markovsys: 1
name: t
components:
  - name: 1st
    modes: [{name: failed, rate: 1.0e-3}]
