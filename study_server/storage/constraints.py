"""A migration that changes a table's unique constraints, on either database.

PostgreSQL drops and adds a constraint with ``ALTER TABLE``. SQLite cannot drop one, so the
table is made again (its declaration in the metadata, its indexes with it) and its rows are
copied into it, all in the migration's transaction. The tables that refer to it do so by
name and keep doing so; their foreign keys are checked at the commit (deferred), so a row
that would be left without its parent refuses the whole migration instead.
"""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import Connection, Table, UniqueConstraint, inspect
from sqlalchemy.schema import AddConstraint

__all__ = ["replace_unique_constraints"]


def replace_unique_constraints(connection: Connection, table: Table,
                               dropped: Sequence[Sequence[str]]) -> None:
    """Drop ``table``'s unique constraints on each column list of ``dropped`` and add every
    named unique constraint of the metadata's ``table`` that the database lacks; the rows
    stay. Nothing happens when the database has none of ``dropped``."""
    unique = inspect(connection).get_unique_constraints(table.name)
    old = [found for found in unique if list(found["column_names"]) in map(list, dropped)]
    if not old:
        return
    if connection.dialect.name == "sqlite":
        _make_again(connection, table)
        return
    for found in old:
        connection.exec_driver_sql(f'ALTER TABLE {table.name} DROP CONSTRAINT "{found["name"]}"')
    present = {found["name"] for found in unique}
    for constraint in table.constraints:
        if isinstance(constraint, UniqueConstraint) and constraint.name not in present:
            connection.execute(AddConstraint(constraint))


def _make_again(connection: Connection, table: Table) -> None:
    """SQLite: ``table`` made again from the metadata, with the rows of the columns the old
    one shares with it."""
    kept = f"{table.name}_rows_before_migration"
    old_columns = {column["name"] for column in inspect(connection).get_columns(table.name)}
    names = ", ".join(column.name for column in table.columns if column.name in old_columns)
    connection.exec_driver_sql("PRAGMA defer_foreign_keys=ON")  # until this commit
    connection.exec_driver_sql(f"CREATE TABLE {kept} AS SELECT * FROM {table.name}")
    connection.exec_driver_sql(f"DROP TABLE {table.name}")
    table.create(connection)
    connection.exec_driver_sql(f"INSERT INTO {table.name} ({names}) SELECT {names} FROM {kept}")
    connection.exec_driver_sql(f"DROP TABLE {kept}")
