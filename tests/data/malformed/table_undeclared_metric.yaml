# expect: mission.intervals[0].metric: metric 'head_m' is not returned by the behavioural model 'table'; it returns: flow
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.0e-3}]
mission:
  intervals: [{name: year, duration: 8760, metric: head_m, at_least: 10}]
behavior:
  model: table
  options: {states: {nominal: {flow: 10}}, default: {flow: 0}}
