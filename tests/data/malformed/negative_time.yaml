# expect: mission.times[1]: must be >= 0
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
mission: {times: [8, -1]}
