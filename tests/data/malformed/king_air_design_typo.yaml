# expect: behavior.design.wing_aera_ft2: model 'kingair-climbing-turn' rejects the design
markovsys: 1
name: t
components:
  - name: left_engine
    modes: [{name: failed, rate: 1.6e-5}]
behavior:
  model: kingair-climbing-turn
  design: {wing_aera_ft2: 300}
