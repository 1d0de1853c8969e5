# expect: components[0].requires[0]: component 'pump' requires itself
markovsys: 1
name: t
components:
  - name: pump
    requires: [pump]
    modes: [{name: failed, rate: 1.0e-4}]
