# yaml-language-server: $schema=../../markovsys/spec/schema/spec-v1.json
# A water pumping station: three pumps on one electrical bus, one control valve.
# The behavioural model is the user's own module station_model.py beside this file.
markovsys: 1
name: pumping-station
description: >
  Three centrifugal pumps in parallel lift water through a 2 km pipeline into a
  reservoir. The pumps require the bus: while it is down they stand still, and
  they run again as soon as it is restored. A stuck valve throttles the flow.
  The bus is restored by the electrician on call; pumps and valve wait for the
  yearly overhaul: the question is how the station degrades over a year of
  unattended operation.
time_unit: h
components:
  - name: pump
    count: 3
    description: centrifugal pump with its motor
    requires: [bus]               # no power, no pumping: inoperative while the bus is down
    modes:
      # a stopped pump keeps its failure rate (no dormant_factor): see the README
      - {name: failed, mtbf: 8000}
  - name: bus
    description: the 400 V bus that feeds every pump motor
    modes:
      - {name: failed, mtbf: 50000, repair_rate: 0.125}   # restored in 8 h on average
  - name: valve
    description: discharge control valve; when stuck it is jammed part-closed
    modes:
      - {name: stuck, mtbf: 30000}
state_space:
  max_events: 3                 # four failure events go to 'truncated'
  order: aggregated
mission:
  times: [24, 720, 4380, 8760]           # a day, a month, half a year, a year
  intervals:                              # one year: winter and summer demand
    - {name: winter, duration: 4380, metric: flow_m3_per_h, at_least: 250}
    - {name: summer, duration: 4380, metric: flow_m3_per_h, at_least: 350}
behavior:
  model: station_model:PumpingStation    # found beside this spec
  timeout_s: 30
  design:
    pump_count: 3
    pump_shutoff_head_m: 60.0
    pump_max_flow_m3_per_h: 250.0
    pipe_diameter_m: 0.30
    pipe_length_m: 2000.0
    static_lift_m: 25.0
  options:
    friction_factor: 0.02
    valve_loss_stuck: 60.0
classes:                                  # worst first
  - name: system_loss
    description: less than the minimum supply
    when: {metric: flow_m3_per_h, below: 150}
  - name: mission_loss
    description: the minimum supply, but not the peak demand
    when: {metric: flow_m3_per_h, below: 300}
  - name: operational
