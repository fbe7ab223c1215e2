"""The picture of a learned plot graph (agents/story_learning/drawing.py): what its boxes say
when the font has no glyph for a character of an event's name."""

from __future__ import annotations

import warnings

from agents.story_learning.drawing import GraphOutline, draw_outline, spelled_out


def test_a_character_the_font_lacks_is_spelled_by_its_name():
    def below_emoji(code: int) -> bool:
        return code < 0x2000

    assert spelled_out("🏥 2", below_emoji) == "[hospital] 2"
    assert spelled_out("💊\ufe0f pills", below_emoji) == "[pill] pills"  # no selector
    assert spelled_out("go to the café", below_emoji) == "go to the café"


def test_an_event_named_from_emoji_is_drawn_without_a_missing_glyph():
    outline = GraphOutline(names=("leave home", "🏥 2", "💊"),
                           precedence=frozenset({("leave home", "🏥 2"), ("🏥 2", "💊")}),
                           optional=frozenset(), rare={}, excluded_pairs=(), stories=3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pictures = draw_outline(outline, ("png", "svg"))
    assert not [w for w in caught if "missing from font" in str(w.message)]
    assert pictures["png"].startswith(b"\x89PNG") and b"<svg" in pictures["svg"]
