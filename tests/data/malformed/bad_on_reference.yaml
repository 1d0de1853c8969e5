# expect: cascades[0].on: refers to the undefined mode 'bus.fail'
markovsys: 1
name: t
components:
  - name: bus
    modes: [{name: failed, rate: 1.0e-3}]
cascades:
  - {on: bus.fail, then: [bus.failed]}
