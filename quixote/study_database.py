"""The study database a command reads: one that is not there, or that holds none of what the
command reads, is one ``ValueError`` naming it (``quixote`` prints it as one line and exits
2), and no file is made.

SQLite makes a missing database file the moment anything connects to it, so for an SQLite
URL the file's existence is checked before any connection; then the tables (or views) the
command reads are looked for. The commands that make a database, ``quixote serve``,
``quixote demo`` and ``quixote workbench create``, do not call this: a study starts there.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import sqlalchemy as sa
from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError, DBAPIError

__all__ = ["MADE_BY", "check_study_database"]

MADE_BY = "expected a study's database, made by `quixote serve`"
"""What a command expects of a database, said at the end of each refusal."""


def check_study_database(url: str, tables: Sequence[str], expected: str = MADE_BY) -> str:
    """Check that ``url`` names a database that exists and holds every table or view of
    ``tables``; ``ValueError`` naming it (password hidden) otherwise. Returns that name."""
    try:
        parsed = make_url(url)
    except ArgumentError:
        raise ValueError(f"database URL {url!r} is not valid; expected an SQLAlchemy URL "
                         "such as sqlite:///study.sqlite3") from None
    shown = parsed.render_as_string(hide_password=True)
    if parsed.get_backend_name() == "sqlite":
        if parsed.database in (None, "", ":memory:"):
            raise ValueError(f"database {shown} is in memory, so it holds nothing; {expected}")
        if not Path(parsed.database).is_file():
            raise ValueError(f"database {shown} does not exist (no file {parsed.database}); "
                             f"{expected}")
    try:
        engine = sa.create_engine(url)
    except (ArgumentError, ImportError) as error:  # an unknown dialect or a missing driver
        raise ValueError(f"database {shown} cannot be opened: {error}") from None
    try:
        with engine.connect() as connection:
            inspector = sa.inspect(connection)
            present = set(inspector.get_table_names()) | set(inspector.get_view_names())
    except DBAPIError as error:  # not a database file, a server that refuses, no such database
        reason = str(error.orig).strip().splitlines()[0] if error.orig else str(error)
        raise ValueError(f"database {shown} cannot be read ({reason}); {expected}") from None
    finally:
        engine.dispose()
    if not present:
        raise ValueError(f"database {shown} is empty (no tables); {expected}")
    missing = [name for name in tables if name not in present]
    if missing:
        raise ValueError(f"database {shown} has no table or view "
                         f"{', '.join(map(repr, missing))}; {expected}")
    return shown
