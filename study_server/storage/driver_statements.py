"""Core statements compiled once per dialect and run on the database driver's own cursor.

SQLAlchemy's ``Connection.execute`` costs several times what the driver takes for a small
statement (its execution context, events, result processing: a session looked up by its key
took 23-32 microseconds here, against 7-9 through this module), and a play's step is a
handful of small statements on the hot path. :class:`DriverStatement` keeps the statement written in Core (so it is the same
on SQLite and PostgreSQL), compiles it once for each dialect it meets, and runs it on the
driver's cursor of the connection's own transaction (the same transaction, locks and
savepoints as every other statement on that connection). Rows come back as named tuples
whose booleans are Python ``bool`` (SQLite stores them as 0/1), as SQLAlchemy's would.

The driver's errors are raised as SQLAlchemy's (``sqlalchemy.exc.IntegrityError``, ...), so
callers catch the same exceptions whichever path ran the statement.
"""

from __future__ import annotations

import collections
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

from sqlalchemy import Boolean, Connection, Executable, Select
from sqlalchemy.exc import DBAPIError

__all__ = ["DriverStatement", "driver_savepoint"]


class _Compiled(NamedTuple):
    sql: str
    positional: bool
    """A positional paramstyle (SQLite's ``?``) rather than a named one (psycopg's
    ``%(name)s``)."""
    binds: tuple[tuple[str, str | None, Any], ...]
    """Per parameter of the SQL, in order: its name there, the key of the caller's value
    (None: a value written in the statement, such as the 1 of ``n + 1``), that value."""
    record: type | None
    converters: tuple[Callable[[Any], Any] | None, ...]


class DriverStatement:
    """``statement`` (a Core statement whose values are named ``bindparam``\\ s or written
    in it), run on the driver. The values go to the driver as they are, without
    SQLAlchemy's type processing: text, numbers, booleans and None, not JSON or dates."""

    def __init__(self, statement: Executable) -> None:
        self.statement = statement
        self._compiled: dict[str, _Compiled] = {}

    def _for(self, connection: Connection) -> _Compiled:
        dialect = connection.dialect
        found = self._compiled.get(dialect.name)
        if found is not None:
            return found
        compiled = self.statement.compile(dialect=dialect)
        by_name = {name: bind for bind, name in compiled.bind_names.items()}
        order = compiled.positiontup if compiled.positiontup is not None else list(by_name)
        binds = tuple((name, by_name[name].key if by_name[name].required else None,
                       None if by_name[name].required else by_name[name].value)
                      for name in order)
        record, converters = None, ()
        if isinstance(self.statement, Select):
            columns = list(self.statement.selected_columns)
            record = collections.namedtuple("Record", [column.key for column in columns])
            converters = tuple(_boolean if isinstance(column.type, Boolean) else None
                               for column in columns)
        found = _Compiled(compiled.string, compiled.positiontup is not None, binds, record,
                          converters)
        self._compiled[dialect.name] = found  # the same value whichever thread stores it
        return found

    def _cursor(self, connection: Connection, params: Mapping[str, Any]):
        compiled = self._for(connection)
        if compiled.positional:
            values: Any = tuple(value if key is None else params[key]
                                for _, key, value in compiled.binds)
        else:
            values = {name: value if key is None else params[key]
                      for name, key, value in compiled.binds}
        cursor = connection.connection.dbapi_connection.cursor()
        try:
            cursor.execute(compiled.sql, values)
        except connection.dialect.loaded_dbapi.Error as error:
            cursor.close()
            raise DBAPIError.instance(compiled.sql, values, error,
                                      connection.dialect.loaded_dbapi.Error,
                                      dialect=connection.dialect) from error
        return compiled, cursor

    def first(self, connection: Connection, params: Mapping[str, Any]) -> Any | None:
        """The first row of a ``SELECT`` (a named tuple), or None."""
        compiled, cursor = self._cursor(connection, params)
        try:
            row = cursor.fetchone()
        finally:
            cursor.close()
        if row is None:
            return None
        return _record(compiled, row)

    def all(self, connection: Connection, params: Mapping[str, Any]) -> list[Any]:
        """Every row of a ``SELECT`` (named tuples), in the order the database gives them."""
        compiled, cursor = self._cursor(connection, params)
        try:
            rows = cursor.fetchall()
        finally:
            cursor.close()
        return [_record(compiled, row) for row in rows]

    def run(self, connection: Connection, params: Mapping[str, Any]) -> int:
        """Run an ``INSERT``/``UPDATE``/``DELETE``; the number of rows it touched."""
        _, cursor = self._cursor(connection, params)
        try:
            return cursor.rowcount
        finally:
            cursor.close()


def _record(compiled: _Compiled, row: Any) -> Any:
    """A driver's row as the statement's named tuple, its booleans ``bool``."""
    if any(compiled.converters):
        row = [value if convert is None or value is None else convert(value)
               for convert, value in zip(compiled.converters, row, strict=True)]
    return compiled.record(*row)


def _boolean(value: Any) -> bool:
    return bool(value)


def driver_savepoint(connection: Connection, name: str, action: str) -> None:
    """``SAVEPOINT name`` (``action`` ``"begin"``), ``RELEASE SAVEPOINT name``
    (``"release"``) or ``ROLLBACK TO SAVEPOINT name`` then release (``"rollback"``), on
    the driver's cursor of ``connection``'s transaction (SQLite and PostgreSQL spell them
    alike)."""
    if not name.isidentifier():
        raise ValueError(f"savepoint name {name!r} is not valid; expected an identifier")
    sql = {"begin": (f"SAVEPOINT {name}",),
           "release": (f"RELEASE SAVEPOINT {name}",),
           "rollback": (f"ROLLBACK TO SAVEPOINT {name}", f"RELEASE SAVEPOINT {name}")}
    if action not in sql:
        raise ValueError(f"savepoint action {action!r} is not valid; expected 'begin', "
                         "'release' or 'rollback'")
    cursor = connection.connection.dbapi_connection.cursor()
    try:
        for statement in sql[action]:
            cursor.execute(statement)
    finally:
        cursor.close()
