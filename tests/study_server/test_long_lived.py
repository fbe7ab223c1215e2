"""The server's long-lived objects leave the garbage collector's walk; garbage does not."""

from __future__ import annotations

import gc
import weakref

from study_server.serving.long_lived import freeze_long_lived


class _Node:
    def __init__(self) -> None:
        self.other: _Node | None = None


def test_freezing_collects_garbage_first_and_freezes_what_lives():
    kept = _Node()
    cycle_a, cycle_b = _Node(), _Node()
    cycle_a.other, cycle_b.other = cycle_b, cycle_a  # garbage only a collection frees
    garbage = weakref.ref(cycle_a)
    del cycle_a, cycle_b
    gc.unfreeze()
    try:
        freeze_long_lived()
        assert garbage() is None  # collected, not frozen
        frozen = gc.get_freeze_count()
        assert frozen > 1000  # the interpreter's and the test's objects
        assert not any(obj is kept for obj in gc.get_objects())  # out of every generation
    finally:
        gc.unfreeze()
    assert any(obj is kept for obj in gc.get_objects())
