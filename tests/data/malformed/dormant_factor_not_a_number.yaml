# expect: components[1].modes[0].dormant_factor: expected a number in [0, 1], got 'half'
markovsys: 1
name: t
components:
  - name: bus
    modes: [{name: failed, rate: 1.0e-5}]
  - name: pump
    requires: [bus]
    modes: [{name: failed, rate: 1.0e-4, dormant_factor: half}]
