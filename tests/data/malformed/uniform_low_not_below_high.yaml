# expect: components[0].modes[0].distribution.uniform.high: must be > low (0.0002), got 0.0001
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.5e-4, distribution: {uniform: {low: 2.0e-4, high: 1.0e-4}}}]
