"""The server's playback rules, as pure functions and through the sequential layout."""

from __future__ import annotations

import pytest

from study_server.phases.comparisons.playback import (
    TOLERANCE_SECONDS,
    PlaybackError,
    check_end,
    elapsed_seconds,
    replay_seconds,
    watch_seconds_value,
)

SHOWN = "2026-01-01T12:00:00.000000Z"


def at(seconds: float) -> str:
    """``SHOWN`` plus ``seconds``, in the schema's format."""
    whole, fraction = divmod(round(seconds * 1e6), 1_000_000)
    minutes, second = divmod(whole, 60)
    return f"2026-01-01T12:{minutes:02d}:{second:02d}.{fraction:06d}Z"


def test_a_replay_lasts_its_steps_at_the_speed():
    assert replay_seconds({"steps": [{}] * 45}, 3.0) == 15.0
    assert elapsed_seconds(SHOWN, at(15.25)) == pytest.approx(15.25)
    with pytest.raises(ValueError, match="speed 0 is not valid"):
        replay_seconds({"steps": []}, 0)


def test_an_end_is_accepted_from_the_length_less_the_tolerance():
    length = 10.0
    earliest = length - TOLERANCE_SECONDS
    report = check_end(1, length, SHOWN, at(earliest), earliest, 3.0)
    assert (report.watch_seconds, report.server_seconds) == (earliest, pytest.approx(earliest))
    with pytest.raises(PlaybackError, match="could start 9.4 s ago") as refused:
        check_end(1, length, SHOWN, at(earliest - 0.1), earliest - 0.1, 3.0)
    assert refused.value.status == 409
    with pytest.raises(PlaybackError, match="not been shown yet") as refused:
        check_end(2, length, None, at(60), 10.0, 3.0)
    assert refused.value.status == 409


@pytest.mark.parametrize("claimed", [0.0, 9.4, 30.6, 3600.0])
def test_a_claimed_watch_time_must_have_been_possible(claimed):
    with pytest.raises(PlaybackError, match=f"watch_seconds {claimed:g} is not possible") as e:
        check_end(1, 10.0, SHOWN, at(30.0), claimed, 3.0)
    assert e.value.status == 400
    for fine in (9.5, 10.0, 30.5):
        assert check_end(1, 10.0, SHOWN, at(30.0), fine, 3.0).watch_seconds == fine


@pytest.mark.parametrize("value", [True, "3", None, float("nan"), float("inf"), -1,
                                   10 ** 400])
def test_watch_seconds_must_be_a_finite_number(value):
    with pytest.raises(PlaybackError, match="watch_seconds .* is not valid"):
        watch_seconds_value(value)


def test_in_the_sequential_layout_the_second_can_end_only_after_the_first(make_app, kit):
    app = make_app(stimulus={"layout": "sequential"})
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    token = person.state()["comparison"]
    payload = person.client.get(f"/api/comparisons/{token}").get_json()
    first, second = kit.replay_lengths(payload)
    response = person.post_json(f"/api/comparisons/{token}/ended",
                                {"replay": 2, "watch_seconds": second})
    assert response.status_code == 409
    assert "after the first replay has ended" in response.get_json()["error"]
    for replay, length in ((1, first), (2, second)):
        response = person.post_json(f"/api/comparisons/{token}/ended",
                                    {"replay": replay, "watch_seconds": length})
        assert response.status_code == 200, response.data
