# expect: components[0].modes[0].distribution.gamma.shape: must be > 0, got 0
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.0e-4, distribution: {gamma: {shape: 0, scale: 5.0e-5}}}]
