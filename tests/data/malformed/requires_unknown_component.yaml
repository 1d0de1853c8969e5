# expect: components[1].requires[0]: refers to the undefined component 'buss'
markovsys: 1
name: t
components:
  - name: bus
    modes: [{name: failed, rate: 1.0e-5}]
  - name: pump
    requires: [buss]
    modes: [{name: failed, rate: 1.0e-4}]
