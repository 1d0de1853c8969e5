# The spec example of the README when the golden outputs were captured (frozen).
markovsys: 1                      # spec format version
name: king-air-200
time_unit: h                      # every rate is per this unit
components:
  - name: left_engine
    modes:
      - {name: failed, rate: 1.6e-5}          # or mtbf: 62500 (exactly one of the two)
  - name: ailerons
    modes: [{name: stuck, rate: 2.0e-6, repair_rate: 0.5}]
  - name: bus
    modes: [{name: failed, rate: 1.0e-5}]
  - name: pump
    count: 3                      # identical units: states count how many have failed
    modes: [{name: failed, rate: 1.0e-4}]
cascades:
  - {on: bus.failed, then: ['pump.failed*all'], probability: 1.0}
state_space:
  max_events: 3
  order: aggregated
mission:
  times: [8, 20000, 43800]
