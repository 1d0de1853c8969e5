# expect: expected a mapping at the top level
- just
- a list
