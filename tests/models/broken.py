"""A test model module that cannot be imported."""

raise ImportError("broken.py is broken on purpose (a missing simulator library)")
