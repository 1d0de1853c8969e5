# expect: cascades[0].then[0]: refers to the undefined mode 'pump.failed'
markovsys: 1
name: t
components:
  - name: bus
    modes: [{name: failed, rate: 1.0e-3}]
  - name: pumps
    modes: [{name: failed, rate: 1.0e-3}]
cascades:
  - {on: bus.failed, then: [pump.failed]}
