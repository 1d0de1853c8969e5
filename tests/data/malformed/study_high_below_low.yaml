# expect: study.variables.v.high: high (1) must be greater than low (3)
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
behavior:
  model: table
  options: {default: {x: 1.0}}
study:
  metric: x
  periods: [8]
  variables:
    v: {low: 3, baseline: 2, high: 1}
