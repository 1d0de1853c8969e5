# expect: components[1].requires[0]: requires form a cycle: a requires b requires a
markovsys: 1
name: t
components:
  - name: a
    requires: [b]
    modes: [{name: failed, rate: 1.0e-4}]
  - name: b
    requires: [a]
    modes: [{name: failed, rate: 1.0e-4}]
