# expect: components[1].requires[1]: 'bus' appears twice in the requires of 'pump'
markovsys: 1
name: t
components:
  - name: bus
    modes: [{name: failed, rate: 1.0e-5}]
  - name: pump
    requires: [bus, bus]
    modes: [{name: failed, rate: 1.0e-4}]
