# yaml-language-server: $schema=../markovsys/spec/schema/spec-v1.json
# A HECS-like computer system as a fault tree (docs/fault-trees.md), after the
# Hypothetical Example Computer System described in the NASA Fault Tree Handbook with
# Aerospace Applications (Stamatelatos et al., 2002): two processors sharing one cold
# spare, five memory modules of which three must work, reached through two memory
# interface units, two redundant buses on one power supply, and the application
# software. The rates are illustrative, per hour; specs/hecs.dft is the same tree in
# the Galileo format.
markovsys: 1
name: hecs
description: HECS-like computer system (fault tree)
time_unit: h
mission: {times: [1000, 5000, 10000]}
fault_tree:
  top: system
  classes:
    - {name: system_loss, gate: system}             # the computer system is down
    - {name: mission_loss, gate: memory_degraded}   # two memory modules are lost
  gates:
    - {name: system, type: or, inputs: [processors, memory, buses, software]}
    - {name: processors, type: and, inputs: [cpu_a, cpu_b]}
    - {name: cpu_a, type: spare, inputs: [proc_a, proc_spare]}
    - {name: cpu_b, type: spare, inputs: [proc_b, proc_spare]}
    - {name: memory, type: vot, k: 3, inputs: [mem_1, mem_2, mem_3, mem_4, mem_5]}
    - {name: memory_degraded, type: vot, k: 2, inputs: [mem_1, mem_2, mem_3, mem_4, mem_5]}
    - {name: miu_1_loss, type: fdep, inputs: [miu_1, mem_1, mem_2, mem_3]}
    - {name: miu_2_loss, type: fdep, inputs: [miu_2, mem_3, mem_4, mem_5]}
    - {name: buses, type: and, inputs: [bus_1, bus_2]}
    - {name: power_loss, type: fdep, inputs: [power, bus_1, bus_2]}
  events:
    - {name: proc_a, rate: 1.0e-4}
    - {name: proc_b, rate: 1.0e-4}
    - {name: proc_spare, rate: 1.0e-4, dormancy: 0.0}
    - {name: mem_1, rate: 6.0e-5}
    - {name: mem_2, rate: 6.0e-5}
    - {name: mem_3, rate: 6.0e-5}
    - {name: mem_4, rate: 6.0e-5}
    - {name: mem_5, rate: 6.0e-5}
    - {name: miu_1, rate: 5.0e-5}
    - {name: miu_2, rate: 5.0e-5}
    - {name: bus_1, rate: 1.0e-5}
    - {name: bus_2, rate: 1.0e-5}
    - {name: power, rate: 2.0e-5}
    - {name: software, prob: 1.0e-4}
