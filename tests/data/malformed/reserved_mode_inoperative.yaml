# expect: components[1].modes[0].name: the mode name 'inoperative' is reserved
markovsys: 1
name: t
components:
  - name: bus
    modes: [{name: failed, rate: 1.0e-5}]
  - name: pump
    requires: [bus]
    modes: [{name: inoperative, rate: 1.0e-4}]
