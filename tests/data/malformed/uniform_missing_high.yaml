# expect: components[0].modes[0].distribution.uniform: 'high' is required but missing
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.0e-4, distribution: {uniform: {low: 1.0e-5}}}]
