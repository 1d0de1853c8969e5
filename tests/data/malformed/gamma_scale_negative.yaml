# expect: components[0].modes[0].distribution.gamma.scale: must be > 0, got -1
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.0e-4, distribution: {gamma: {shape: 2, scale: -1}}}]
