"""Replays: each agent's rollout under each condition, recorded in a versioned JSON format,
rendered (frames, GIF, MP4, storyboard, HTML player) and exported.

Second stage of the pipeline: policies x conditions -> replays -> the study server. The
study server reads a replay folder's manifest (:func:`load_manifest`), serves each replay's
:func:`participant_view`, and serves the browser player ``replays/static/player.js``
(:func:`player_script_path`), the same script the HTML export inlines.
"""

from replays.manifest import (
    MANIFEST_FORMAT,
    MANIFEST_NAME,
    MANIFEST_VERSION,
    load_manifest,
    manifest_replays,
)
from replays.participant import PARTICIPANT_FORMAT, PARTICIPANT_VERSION, participant_view
from replays.replay_format import (
    REPLAY_FORMAT,
    REPLAY_VERSION,
    InvalidReplayError,
    load_replay,
    read_schema,
    validate_replay,
    write_replay,
)
from replays.static_assets import player_script, player_script_path

__all__ = [
    "InvalidReplayError",
    "MANIFEST_FORMAT",
    "MANIFEST_NAME",
    "MANIFEST_VERSION",
    "PARTICIPANT_FORMAT",
    "PARTICIPANT_VERSION",
    "REPLAY_FORMAT",
    "REPLAY_VERSION",
    "load_manifest",
    "manifest_replays",
    "load_replay",
    "participant_view",
    "player_script",
    "player_script_path",
    "read_schema",
    "validate_replay",
    "write_replay",
]
