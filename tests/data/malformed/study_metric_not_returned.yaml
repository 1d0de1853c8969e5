# expect: study.metric: metric 'g' is not returned by the behavioural model 'table'; it returns: flow
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.0e-3}]
behavior:
  model: table
  options: {default: {flow: 0}}
study:
  metric: g
  periods: [8]
