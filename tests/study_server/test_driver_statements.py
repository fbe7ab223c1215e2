"""Core statements run on the driver's cursor give what SQLAlchemy's own execution gives
(rows, booleans, missing rows, counts, the same exception types) and share the
connection's transaction and savepoints. On SQLite and on a real PostgreSQL."""

from __future__ import annotations

import secrets

import pytest
from sqlalchemy import Boolean, Column, Integer, MetaData, String, Table, bindparam, select
from sqlalchemy.exc import IntegrityError

from study_server.storage.db import (
    create_study_engine,
    read_transaction,
    sqlite_url,
    write_transaction,
)
from study_server.storage.driver_statements import DriverStatement, driver_savepoint


@pytest.fixture(params=["sqlite", "postgresql"])
def engine_and_table(request, tmp_path):
    """An engine and a fresh table (text key, integer, boolean) on it."""
    if request.param == "sqlite":
        engine = create_study_engine(sqlite_url(tmp_path / "d.db"))
    else:
        engine = create_study_engine(request.getfixturevalue("postgres_url"))
    table = Table(f"driver_{secrets.token_hex(4)}", MetaData(),
                  Column("k", String(16), primary_key=True), Column("n", Integer),
                  Column("flag", Boolean, nullable=False))
    table.create(engine)
    yield engine, table
    table.drop(engine)
    engine.dispose()


def statements(table):
    return {
        "insert": DriverStatement(table.insert().values(
            k=bindparam("k"), n=bindparam("n"), flag=bindparam("flag"))),
        "one": DriverStatement(select(table).where(table.c.k == bindparam("k"))
                               .with_for_update()),
        "bump": DriverStatement(table.update().where(table.c.n >= bindparam("least"))
                                .values(n=table.c.n + 1)),
    }


def test_rows_counts_and_booleans_are_sqlalchemys(engine_and_table):
    engine, table = engine_and_table
    run = statements(table)
    with write_transaction(engine) as connection:
        assert run["insert"].run(connection, {"k": "a", "n": 1, "flag": True}) == 1
        assert run["insert"].run(connection, {"k": "b", "n": 5, "flag": False, "extra": 0}) == 1
        assert run["insert"].run(connection, {"k": "c", "n": None, "flag": True}) == 1
        assert run["bump"].run(connection, {"least": 1}) == 2  # a and b; NULL stays
    with read_transaction(engine) as connection:
        for key in ("a", "b", "c"):
            mine = run["one"].first(connection, {"k": key})
            theirs = connection.execute(select(table).where(table.c.k == key)).one()
            assert tuple(mine) == tuple(theirs)
            assert type(mine.flag) is bool and mine.flag is theirs.flag
            assert mine.k == key
        assert run["one"].first(connection, {"k": "missing"}) is None
        assert (run["one"].first(connection, {"k": "a"}).n,
                run["one"].first(connection, {"k": "b"}).n) == (2, 6)
    # a missing parameter is not a NULL
    with pytest.raises(KeyError, match="flag"), write_transaction(engine) as connection:
        run["insert"].run(connection, {"k": "d", "n": 1})


def test_driver_errors_are_sqlalchemys_and_savepoints_roll_back_alone(engine_and_table):
    engine, table = engine_and_table
    run = statements(table)
    with write_transaction(engine) as connection:
        run["insert"].run(connection, {"k": "kept", "n": 1, "flag": True})
        driver_savepoint(connection, "first", "begin")
        with pytest.raises(IntegrityError):
            run["insert"].run(connection, {"k": "kept", "n": 2, "flag": False})
        driver_savepoint(connection, "first", "rollback")  # PostgreSQL: usable again
        driver_savepoint(connection, "second", "begin")
        run["insert"].run(connection, {"k": "undone", "n": 3, "flag": True})
        driver_savepoint(connection, "second", "rollback")
        driver_savepoint(connection, "third", "begin")
        run["insert"].run(connection, {"k": "released", "n": 4, "flag": False})
        driver_savepoint(connection, "third", "release")
    with read_transaction(engine) as connection:
        keys = connection.scalars(select(table.c.k).order_by(table.c.k)).all()
    assert keys == ["kept", "released"]
    with write_transaction(engine) as connection:
        for name, action in (("no spaces", "begin"), ("x; DROP", "begin"), ("ok", "commit")):
            with pytest.raises(ValueError, match="savepoint"):
                driver_savepoint(connection, name, action)
