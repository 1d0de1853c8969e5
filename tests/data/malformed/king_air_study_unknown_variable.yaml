# expect: study.variables.wing_area: the behavioural model 'kingair-climbing-turn' has no design variable 'wing_area'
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
    wing_area: {low: 272.7, baseline: 303.0, high: 333.3}
