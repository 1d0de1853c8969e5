# expect: components[1].name: duplicate component name 'a'
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
