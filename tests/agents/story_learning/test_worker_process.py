"""A worker process: answers in order in a child that prepared once, an error in the child
raised here, a dead child an error and not a hang, requests answered each with its own,
closed for good."""

import importlib
import os
import textwrap
import time
from pathlib import Path

import pytest

from agents.story_learning.worker_process import WorkerProcess

CHILD = textwrap.dedent('''
    import os

    PREPARED = []


    def prepare(*args):
        PREPARED.append(args)
        print("loaded")  # a library's print: it reaches no answer


    def cannot_prepare():
        raise ImportError("no such library")


    def answer(request):
        if request == "die":
            os._exit(3)
        if request == "fail":
            raise KeyError("no such thing")
        return request, os.getpid(), PREPARED
''')


@pytest.fixture
def child(tmp_path, monkeypatch):
    (tmp_path / "worker_child.py").write_text(CHILD, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))  # the child imports from this path
    return importlib.import_module("worker_child")


def _running(pid: int) -> bool:
    return Path(f"/proc/{pid}").exists()


def test_answers_come_back_in_a_child_and_the_child_ends(child):
    with WorkerProcess(child.prepare, "the test worker", "model") as worker:
        answer = worker.submit(child.answer, [1, "two"])
        value, pid, prepared = answer()
        assert value == [1, "two"]
        assert pid == worker.pid != os.getpid()
        assert prepared == [("model",)]  # prepared once, with its arguments
        assert worker.submit(child.answer, {"x": 2})()[::2] == ({"x": 2}, [("model",)])
        assert answer()[0] == [1, "two"]  # the same value when asked again
        assert _running(pid)
    assert not _running(pid)
    assert child.PREPARED == []  # nothing prepared here
    with pytest.raises(ValueError, match="the test worker's process has been closed"):
        worker.submit(child.answer, 1)


def test_an_error_in_the_child_is_raised_here_and_the_child_goes_on(child):
    with WorkerProcess(child.prepare, "the test worker") as worker:
        with pytest.raises(RuntimeError, match="the test worker failed: KeyError: 'no such"):
            worker.submit(child.answer, "fail")()
        assert worker.submit(child.answer, 5)()[0] == 5


def test_a_dead_child_is_an_error_not_a_hang(child):
    with WorkerProcess(child.prepare, "the test worker") as worker:
        start = time.monotonic()
        with pytest.raises(RuntimeError, match="the test worker's process ended"):
            worker.submit(child.answer, "die")()
        assert time.monotonic() - start < 30
        with pytest.raises(RuntimeError, match="process ended"):
            worker.submit(child.answer, 1)()


def test_a_child_that_cannot_start_is_an_error(child):
    with (WorkerProcess(child.cannot_prepare, "the test worker") as worker,
          pytest.raises(RuntimeError, match="the test worker's process ended")):
        worker.submit(child.answer, 1)()


def test_requests_sent_together_are_answered_each_with_its_own(child):
    with WorkerProcess(child.prepare, "the test worker") as worker:
        answers = [worker.submit(child.answer, n) for n in range(5)]
        assert [answer()[0] for answer in reversed(answers)] == [4, 3, 2, 1, 0]
