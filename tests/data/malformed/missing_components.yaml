# expect: 'components' is required
markovsys: 1
name: t
