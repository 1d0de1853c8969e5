# expect: classes[0].when.any[1].metric: metric 'ps_ft_mn' is not returned by the behavioural model 'kingair-climbing-turn'
markovsys: 1
name: t
components:
  - name: left_engine
    modes: [{name: failed, rate: 1.6e-5}]
behavior:
  model: kingair-climbing-turn
classes:
  - name: mission_loss
    when: {any: [{metric: lost, at_least: 1}, {metric: ps_ft_mn, below: 300}]}
  - name: operational
