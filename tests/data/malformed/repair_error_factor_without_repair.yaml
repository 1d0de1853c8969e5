# expect: components[0].modes[0].repair_error_factor: the mode has no 'repair_rate', so there is no repair rate to be uncertain about
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.0e-4, repair_error_factor: 2}]
