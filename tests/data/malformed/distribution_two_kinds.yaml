# expect: components[0].modes[0].distribution: expected exactly one of {gamma: {shape, scale}} and {uniform: {low, high}}
markovsys: 1
name: t
components:
  - name: pump
    modes:
      - name: failed
        rate: 1.0e-4
        distribution: {gamma: {shape: 2, scale: 5.0e-5}, uniform: {low: 1.0e-5, high: 2.0e-4}}
