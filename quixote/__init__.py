"""The ``quixote`` command: one entry point whose subcommands the pipeline's packages contribute.

Its version is the installed package's (:func:`agents.package_version.package_version`)."""

__all__: list[str] = []
