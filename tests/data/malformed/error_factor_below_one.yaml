# expect: components[0].modes[0].error_factor: must be >= 1, got 0.5
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.0e-4, error_factor: 0.5}]
