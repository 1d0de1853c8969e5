# expect: components[0].modes[0]: give exactly one of 'rate'
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed}]
