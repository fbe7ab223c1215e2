"""The phase mechanism: the design's ordered phases, their registry, and the journey that
walks them (consent -> instructions -> each phase -> done)."""

from __future__ import annotations

import pytest

from study_server.design import DesignError, load_design, parse_design
from study_server.journey_states import ACTIVE_STATES, JOURNEY_STATES, PHASES, STATES, phase_states
from study_server.phases.registry import load_phase
from study_server.storage.tables import sessions


def test_the_default_design_is_the_papers_single_comparisons_phase():
    design = load_design()
    assert design.phases == ("comparisons",)
    assert load_phase("comparisons").state == "comparing"


@pytest.mark.parametrize("value", ['[]', '["comparisons", "comparisons"]', '["nope"]',
                                   '"comparisons"', '[1]'])
def test_a_bad_phase_list_is_refused_naming_the_field(value):
    with pytest.raises(DesignError) as caught:
        parse_design(f"[study]\nphases = {value}\n", "bad.toml")
    (line,) = str(caught.value).splitlines()[1:]
    assert line.strip().startswith("bad.toml: line 2: study.phases: ")
    assert "expected a non-empty list of distinct phases from 'comparisons'" in line


def test_every_registered_phase_loads_and_its_states_are_the_journeys():
    for name, state in PHASES.items():
        phase = load_phase(name)
        assert (phase.name, phase.state) == (name, state)
        assert state not in JOURNEY_STATES
        assert len(state) <= sessions.c.state.type.length
        assert state in STATES and state in ACTIVE_STATES
    assert len(set(phase_states())) == len(PHASES)
    with pytest.raises(ValueError, match="phase 'nope' is not registered; expected one of"):
        load_phase("nope")


def test_the_state_names_the_current_phase(app, kit):
    person = kit.Participant(app.test_client())
    state = person.state()
    assert (state["phase"], state["phases"]) == (None, ["comparisons"])
    person.to_comparisons()
    assert person.state()["phase"] == "comparisons"
    kit.walk(person)
    state = person.state()
    assert (state["state"], state["phase"]) == ("completed", None)


def test_leaving_early_is_allowed_in_a_phase_and_not_after_the_end(app, kit):
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    assert person.form("/leave").status_code == 303
    state = person.state()
    assert (state["state"], state["code"]) == ("ended_early",
                                               app.extensions["quixote"].design.early_code)
    response = person.form("/leave")
    assert response.status_code == 409
    assert "not allowed in state 'ended_early'" in response.get_json()["error"]
