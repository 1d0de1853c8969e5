# expect: components[0].modes[0].distribution: give at most one of 'error_factor' (lognormal) and 'distribution'; got both
markovsys: 1
name: t
components:
  - name: pump
    modes:
      - name: failed
        rate: 1.0e-4
        error_factor: 3
        distribution: {gamma: {shape: 2, scale: 5.0e-5}}
