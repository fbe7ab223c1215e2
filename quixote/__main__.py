"""``python -m quixote`` runs the ``quixote`` command."""

from quixote.cli import main

if __name__ == "__main__":  # not when a spawned process imports it (the sentence encoder's)
    raise SystemExit(main())
