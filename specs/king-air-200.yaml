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
