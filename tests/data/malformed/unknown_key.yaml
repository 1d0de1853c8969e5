# expect: components[0].modes[0].rat: unknown key 'rat'
markovsys: 1
name: t
components:
  - name: a
    modes: [{name: failed, rat: 1.0e-3}]
