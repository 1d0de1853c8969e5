# expect: study.rates[1]: 'a.failed:repair' is not a rate of the spec; did you mean a.failed?; valid: a.failed
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
study:
  metric: x
  periods: [8]
  rates: [a.failed, "a.failed:repair"]
