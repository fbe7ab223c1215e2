"""Reading and refusing map files."""

from __future__ import annotations

import pytest

from agents.world_map import Building, load_map, parse_map

GOOD = """\
C....B..
........
........
H.......
........
........
.....P..
.......D
"""


def test_default_map_is_the_paper_layout(world):
    assert (world.width, world.height) == (8, 8)
    assert world.buildings[Building.HOUSE] == (0, 3)
    assert world.buildings[Building.CLINIC] == (0, 0)
    assert world.buildings[Building.BANK] == (5, 0)
    assert world.buildings[Building.DOCTORS_OFFICE] == (7, 7)
    assert world.buildings[Building.PHARMACY] == (5, 6)
    assert world.walls == frozenset()


def test_comments_and_walls_parse():
    text = "# a comment\n\n" + GOOD.replace("H.......", "H.#.....")
    world = parse_map(text)
    assert world.walls == {(2, 3)}
    assert world.rows()[3] == "H.#....."


def test_map_file_round_trips_through_rows(tmp_path):
    path = tmp_path / "w.map"
    path.write_text(GOOD)
    assert "\n".join(load_map(path).rows()) + "\n" == GOOD


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (GOOD.replace("C....B..", "C.......", 1), r"bad.map: the map has no Bank \('B'\)"),
        (GOOD.replace(".......D", "....B..D"), r"line 8, column 5: Bank \('B'\) appears a second time; it is already at line 1, column 6"),
        (GOOD.replace("H.......", "H...x..."), r"line 4, column 5: unknown character 'x'"),
        (GOOD.replace("H.......", "H......"), r"line 4: row has 7 cells, expected 8"),
        (GOOD.replace(".....P..\n.......D", ".....P.#\n......#D"),
         r"line 8, column 8: Doctor's office cannot be reached from the House"),
    ],
    ids=["missing", "doubled", "unknown-character", "ragged", "unreachable"],
)
def test_bad_maps_are_refused_with_line_and_column(text, message):
    with pytest.raises(ValueError, match=message):
        parse_map(text, source="bad.map")


def test_empty_map_is_refused():
    with pytest.raises(ValueError, match="no rows"):
        parse_map("# only a comment\n")
