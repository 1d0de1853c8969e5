# expect: components[0].modes[0].error_factor: must be a finite number below 1e100, got nan
markovsys: 1
name: t
components:
  - name: pump
    modes: [{name: failed, rate: 1.0e-4, error_factor: .nan}]
