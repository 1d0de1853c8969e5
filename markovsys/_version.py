"""The version of markovsys (a base module: reports and the CLI read it without importing
the package facade)."""

__version__ = "0.1.0"
