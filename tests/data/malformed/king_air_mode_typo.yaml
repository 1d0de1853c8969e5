# expect: components[1].modes[0].name: the behavioural model 'kingair-climbing-turn' does not understand the mode 'rudder.jammed'
markovsys: 1
name: t
components:
  - name: left_engine
    modes: [{name: failed, rate: 1.6e-5}]
  - name: rudder
    modes: [{name: jammed, rate: 2.0e-6}]
behavior:
  model: kingair-climbing-turn
