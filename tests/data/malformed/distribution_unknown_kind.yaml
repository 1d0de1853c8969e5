# expect: components[0].modes[0].distribution.normal: unknown key 'normal'; allowed here: gamma, uniform
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.0e-4, distribution: {normal: {mean: 1.0e-4, sd: 1.0e-5}}}]
