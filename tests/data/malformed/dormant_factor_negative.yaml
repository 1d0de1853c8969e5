# expect: components[1].modes[0].dormant_factor: must be >= 0, got -0.5
markovsys: 1
name: t
components:
  - name: bus
    modes: [{name: failed, rate: 1.0e-5}]
  - name: pump
    requires: [bus]
    modes: [{name: failed, rate: 1.0e-4, dormant_factor: -0.5}]
