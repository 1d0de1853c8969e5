# expect: invalid YAML
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}
