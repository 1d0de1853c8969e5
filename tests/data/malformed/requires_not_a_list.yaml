# expect: components[1].requires: expected a list of component names, e.g. [bus], got 'bus'
markovsys: 1
name: t
components:
  - name: bus
    modes: [{name: failed, rate: 1.0e-5}]
  - name: pump
    requires: bus
    modes: [{name: failed, rate: 1.0e-4}]
