"""``python -m quixote`` runs the ``quixote`` command."""

from quixote.cli import main

raise SystemExit(main())
