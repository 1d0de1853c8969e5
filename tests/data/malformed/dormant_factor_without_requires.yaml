# expect: components[0].modes[0].dormant_factor: component 'pump' has no 'requires'
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.0e-4, dormant_factor: 0.5}]
