# expect: name: 'système' is not a valid spec name
markovsys: 1
name: système
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
