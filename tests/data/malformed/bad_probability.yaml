# expect: cascades[0].probability: must be <= 1
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
  - name: b
    modes: [{name: failed, rate: 1.0e-3}]
cascades:
  - {on: a.failed, then: [b.failed], probability: 1.5}
