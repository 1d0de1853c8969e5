"""Shared pytest configuration.

``tests/models`` holds behavioural models that tests load on purpose (some are
broken on purpose), so doctest collection must not import them.
"""

collect_ignore_glob = ["models/*", "data/*"]
