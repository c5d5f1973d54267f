"""The package version (one place: the package, the CLI and run reports read it here)."""

__version__ = "0.2.0"
