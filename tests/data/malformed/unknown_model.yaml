# expect: behavior.model: no behavioural model 'nosuchmodel'
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rate: 1.0e-3}]
behavior: {model: nosuchmodel}
