# expect: asks for 4 units of 'p.failed', which has only 3
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
  - name: p
    count: 3
    modes: [{name: failed, rate: 1.0e-3}]
cascades:
  - {on: a.failed, then: ['p.failed*4']}
