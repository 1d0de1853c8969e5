# Beechcraft Super King Air 200 (USAF C-12C), the case of [Agte2010].
# Three failure modes, no repair; rates per flight hour.
markovsys: 1
name: king-air-200
description: >
  Super King Air 200 in a 90 s full-throttle climbing turn; rudder or ailerons
  stuck at neutral, left engine failed with its propeller feathered.
time_unit: h
components:
  - name: left_engine
    description: PT6A-41; 8e-6 per engine doubled, since only one engine loss is modelled
    modes:
      - {name: failed, rate: 1.6e-5}
  - name: rudder
    modes:
      - {name: stuck, rate: 2.0e-6}
  - name: ailerons
    modes:
      - {name: stuck, rate: 2.0e-6}
state_space:
  max_events: 3
  order: aggregated
mission:
  times: [8, 20000, 43800]     # an 8 h sortie, a 20,000 h lifetime, a 5-year sortie
  intervals:                   # expected availability (eq. 1) over the 8 h sortie
    - {name: sortie, duration: 8, metric: ps_ft_min, at_least: 300}
behavior:
  # JSBSim 6-DoF King Air 200 flying the 90 s climbing turn at 5,000 ft, 140 KCAS,
  # 15 deg right bank; design variables default to the baseline (Table 1).
  model: kingair-climbing-turn
  timeout_s: 120
# Worst first. The paper gives no numeric bounds; these are ours: a departure from
# controlled flight is a system loss; failing to hold a 300 ft/min climb or a 10 deg
# bank in the turn is a mission loss.
classes:
  - name: system_loss
    when: {metric: lost, at_least: 1}
  - name: mission_loss
    when: {any: [{metric: ps_ft_min, below: 300}, {metric: bank_deg, below: 10}]}
  - name: operational
