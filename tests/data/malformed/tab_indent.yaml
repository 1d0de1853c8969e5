# expect: invalid YAML
markovsys: 1
name: t
components:
	- name: a
