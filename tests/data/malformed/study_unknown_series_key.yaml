# expect: study.plots.series.design: unknown key 'design'; did you mean designs?; allowed here: designs, options, states, x, y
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
  plots:
    series:
      states: [nominal]
      design: [baseline]
