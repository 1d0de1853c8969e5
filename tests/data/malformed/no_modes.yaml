# expect: components[0].modes: needs at least 1 item
markovsys: 1
name: t
components:
  - name: a
    modes: []
