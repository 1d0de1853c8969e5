# expect: study.variables.aileron_chord_frac.high: aileron_chord_frac = 0.9 is outside its valid range [0.05, 0.6] -
markovsys: 1
name: t
components:
  - name: left_engine
    modes: [{name: failed, rate: 1.6e-5}]
behavior:
  model: kingair-climbing-turn
study:
  metric: ps_ft_min
  periods: [8]
  variables:
    aileron_chord_frac: {low: 0.153, baseline: 0.23, high: 0.9}
