# expect: behavior.design.wing_aera_ft2: the behavioural model 'kingair-climbing-turn' has no design variable 'wing_aera_ft2'
markovsys: 1
name: t
components:
  - name: left_engine
    modes: [{name: failed, rate: 1.6e-5}]
behavior:
  model: kingair-climbing-turn
  design: {wing_aera_ft2: 300}
