"""Which server ``quixote serve`` serves with: ``--server auto`` (the default) is granian
where the granian extra is installed on Linux, else waitress."""

from __future__ import annotations

import sys
from importlib.util import find_spec

import pytest

from study_server.serving.listen import chosen_server

GRANIAN = find_spec("granian") is not None


@pytest.mark.parametrize("named", ("waitress", "granian"))
def test_a_named_server_is_the_one_served_with(named, without_granian):
    # named, granian is chosen even where it is missing (serve_granian refuses it then)
    assert chosen_server(named) == named


def test_auto_is_waitress_without_the_granian_extra(without_granian, monkeypatch):
    monkeypatch.setattr(sys, "platform", "linux")
    assert chosen_server("auto") == "waitress"


@pytest.mark.skipif(not GRANIAN, reason="the granian extra is not installed")
def test_auto_is_granian_where_it_is_installed_on_linux(monkeypatch):
    monkeypatch.setattr(sys, "platform", "linux")
    assert chosen_server("auto") == "granian"
    # elsewhere granian's worker outlives a serving process killed outright
    monkeypatch.setattr(sys, "platform", "darwin")
    assert chosen_server("auto") == "waitress"


def test_an_unknown_server_is_refused():
    with pytest.raises(ValueError, match="server 'gunicorn' is not one of auto, waitress"):
        chosen_server("gunicorn")


@pytest.mark.skipif(not GRANIAN or sys.platform != "linux",
                    reason="auto serves with granian only where it is installed, on Linux")
def test_quixote_serve_says_which_server_auto_chose(tmp_path, server_process):
    server = server_process(tmp_path / "study.sqlite3")
    assert "serving with granian (--server auto)\n" in server.announced
    named = server_process(tmp_path / "named.sqlite3",
                           extra=("--sessions-per-address", "0", "--server", "waitress"))
    assert "serving with waitress\n" in named.announced


def test_the_description_says_when_auto_chose(without_granian, monkeypatch):
    from study_server.serving.listen import server_description

    monkeypatch.setattr(sys, "platform", "linux")
    assert server_description("auto") == "waitress (--server auto)"
    assert server_description("granian") == "granian"
