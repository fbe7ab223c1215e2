"""The ``quixote`` command: one entry point whose subcommands the pipeline's packages contribute."""

__all__ = ["__version__"]

__version__ = "0.1.0"
