# expect: duplicate key 'name'
markovsys: 1
name: t
name: u
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
