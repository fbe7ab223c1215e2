"""A worker process: answers in order, an error in the child raised here, a dead child an
error and not a hang, one request at a time, closed for good."""

import textwrap
import time

import pytest

from agents.story_learning.worker_process import WorkerProcess

CHILD = textwrap.dedent('''
    import os
    import sys

    from agents.story_learning.worker_process import serve


    def main():
        serve(prepare)


    def prepare():
        print("loaded")  # a library's print must not reach the replies
        return answer


    def answer(request):
        if request == "die":
            os._exit(3)
        if request == "fail":
            raise KeyError("no such thing")
        return (request, os.getpid())
''')


@pytest.fixture
def child_module(tmp_path, monkeypatch):
    (tmp_path / "worker_child.py").write_text(CHILD, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))  # the child imports from this path
    return "worker_child"


def test_answers_come_back_in_a_child_and_the_child_ends(child_module):
    import os

    with WorkerProcess(child_module, "the test worker") as worker:
        answer = worker.submit([1, "two"])
        value, pid = answer()
        assert value == [1, "two"]
        assert pid != os.getpid()
        assert worker.submit({"x": 2})()[0] == {"x": 2}
        child = worker._process
    assert child.poll() is not None
    with pytest.raises(ValueError, match="the test worker's process has been closed"):
        worker.submit(1)


def test_an_error_in_the_child_is_raised_here_and_the_child_goes_on(child_module):
    with WorkerProcess(child_module, "the test worker") as worker:
        with pytest.raises(RuntimeError, match="the test worker failed: KeyError: 'no such"):
            worker.submit("fail")()
        assert worker.submit(5)()[0] == 5


def test_a_dead_child_is_an_error_not_a_hang(child_module):
    with WorkerProcess(child_module, "the test worker") as worker:
        start = time.monotonic()
        with pytest.raises(RuntimeError, match=r"process ended \(exit code 3\)"):
            worker.submit("die")()
        assert time.monotonic() - start < 30
        with pytest.raises(RuntimeError, match="process ended"):
            worker.submit(1)()


def test_a_child_that_cannot_start_is_an_error():
    with (WorkerProcess("no_such_module_here", "the test worker") as worker,
          pytest.raises(RuntimeError, match=r"process ended \(exit code 1\)")):
        worker.submit(1)()


def test_one_request_at_a_time(child_module):
    with WorkerProcess(child_module, "the test worker") as worker:
        answer = worker.submit(1)
        with pytest.raises(ValueError, match="a request unanswered"):
            worker.submit(2)
        assert answer()[0] == 1
        with pytest.raises(ValueError, match="no request to answer"):
            answer()
