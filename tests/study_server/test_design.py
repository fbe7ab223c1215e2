"""The study design file: the paper's defaults, and one clear error per bad field."""

from __future__ import annotations

import hashlib
import tomllib
from importlib import resources

import pytest

from study_server.design import DesignError, load_design, parse_design


def test_default_is_the_papers_study_with_balanced_assignment():
    design = load_design()
    assert design.focal_agent == "quixote"
    assert design.comparison_agents == ("baseline", "human")
    assert design.conditions == ("C1", "C2", "C3")
    assert (design.condition_order, design.pair_order) == ("random", "random")
    assert design.assignment == "balanced"
    assert set(design.answer_labels) == {"first", "second", "both"}
    assert design.completion_code != design.early_code
    text = resources.files("study_server").joinpath("default_study.toml").read_bytes()
    assert design.sha256 == hashlib.sha256(text).hexdigest()


def test_a_file_overrides_only_what_it_names(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text('[study]\nassignment = "random"\n[stimulus]\nlayout = "sequential"\n'
                    'playback_speed = 5\n[completion]\nredirect_url = '
                    '"https://example.org/done?cc={code}"\n')
    design = load_design(path)
    assert (design.assignment, design.layout, design.playback_speed) == (
        "random", "sequential", 5.0)
    assert design.comparison_agents == ("baseline", "human")
    assert design.completion_url("ABC") == "https://example.org/done?cc=ABC"
    assert design.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize(("toml", "expected"), [
    ('[study]\nassignment = "stratified"',
     "study.assignment: 'stratified' is not valid; expected one of 'random', 'balanced'"),
    ('[study]\ncomparison_agents = ["baseline", "robot"]',
     "study.comparison_agents: ['baseline', 'robot'] is not valid"),
    ('[study]\nconditions = ["C1", "C1"]', "study.conditions: ['C1', 'C1'] is not valid"),
    ('[study]\nabandon_after_minutes = -5',
     "study.abandon_after_minutes: -5 is not valid; expected a positive number"),
    ('[stimulus]\nplayback_speed = "fast"', "stimulus.playback_speed: 'fast' is not valid"),
    ('[stimulus]\ncaptions = "yes"', "stimulus.captions: 'yes' is not valid; expected true"),
    ('[stimulus]\nlayout = "grid"', "stimulus.layout: 'grid' is not valid"),
    ('[completion]\nredirect_url = "https://example.org/done"',
     "completion.redirect_url: 'https://example.org/done' is not valid"),
    ('[completion]\nearly_code = "PHARMACY-DONE"', "completion.early_code: 'PHARMACY-DONE'"),
    ('[consent]\nversion = ""', "consent.version: '' is not valid; expected a non-empty"),
    ('[stimulus]\nspeed = 2', "stimulus.speed: unknown field; expected one of layout"),
    ('[extras]\nx = 1', "[extras]: unknown section"),
])
def test_a_bad_field_is_named_with_its_value_and_what_was_expected(toml, expected):
    with pytest.raises(DesignError) as caught:
        parse_design(toml, "bad.toml")
    assert expected in str(caught.value)
    assert str(caught.value).startswith("bad.toml: bad study design:")


def test_every_bad_field_gets_its_own_line():
    with pytest.raises(DesignError) as caught:
        parse_design('[study]\nassignment = 1\npair_order = "x"\n[stimulus]\nrewatch = 0\n')
    lines = str(caught.value).splitlines()[1:]
    assert [line.strip().split(": ")[:3] for line in lines] == [
        ["<string>", "line 3", "study.pair_order"], ["<string>", "line 2", "study.assignment"],
        ["<string>", "line 5", "stimulus.rewatch"]]


def test_a_bad_field_names_its_file_and_line_and_a_default_s_value_its_file():
    with pytest.raises(DesignError) as caught:
        parse_design('# a comment\n\n[stimulus]\nlayout = "sequential"\n'
                     'playback_speed = nan\n[completion]\ncode = "PHARMACY-EARLY"\n',
                     "bad.toml")
    assert str(caught.value).splitlines()[1:] == [
        "  bad.toml: line 5: stimulus.playback_speed: nan is not valid; expected a positive "
        "number of steps per second"]
    with pytest.raises(DesignError) as caught:
        parse_design('[completion]\ncode = "PHARMACY-EARLY"\n', "bad.toml")
    assert "bad.toml: line 2: completion.early_code: 'PHARMACY-EARLY' equals" not in str(
        caught.value)
    assert "bad.toml: completion.early_code: 'PHARMACY-EARLY' equals completion.code" in str(
        caught.value)
    with pytest.raises(DesignError, match="bad.toml: line 1: \\[extras\\]: unknown section"):
        parse_design("[extras]\nx = 1\n", "bad.toml")


def test_not_toml_and_missing_file_are_clear_errors(tmp_path):
    with pytest.raises(DesignError, match="not valid TOML"):
        parse_design("[study\n")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_design(tmp_path / "absent.toml")
    with pytest.raises(TypeError, match="must be a str"):
        parse_design(b"[study]")


def test_the_shipped_file_sets_every_field_it_documents():
    table = tomllib.loads(
        resources.files("study_server").joinpath("default_study.toml").read_text())
    from study_server.journey_states import PHASES
    from study_server.phases.registry import load_phase

    phase_sections = {section for name in PHASES for section in load_phase(name).design_fields}
    assert set(table) == {"study", "question", "consent", "instructions", "stimulus",
                          "completion", "storage"} | phase_sections


def test_a_design_may_compare_quixote_with_the_locality_agent():
    design = parse_design('[study]\ncomparison_agents = ["human", "locality"]', "loc.toml")
    assert design.comparison_agents == ("human", "locality")
    with pytest.raises(DesignError, match="'baseline', 'human', 'locality'"):
        parse_design('[study]\ncomparison_agents = ["robot"]', "bad.toml")


def test_a_locality_design_needs_the_locality_replays(make_app):
    with pytest.raises(ValueError, match="no replay for locality C1, locality C2, locality C3"):
        make_app(study={"comparison_agents": ["human", "locality"]})
