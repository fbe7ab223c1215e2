"""``python -m quixote`` runs the ``quixote`` command."""

from quixote.cli import main

if __name__ == "__main__":  # not when another process imports the module
    raise SystemExit(main())
