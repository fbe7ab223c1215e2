"""The layout of a world, read from a text map a researcher can redraw.

The map file is a grid of characters, one per cell (see ``agents/data/pharmacy_world.map``):
``.`` open ground, ``#`` a wall, and one letter per place marking the cell in front of its
door. Lines that start with ``# `` (hash and space) or are empty are comments. The places and
their letters are the world's (its world file, :mod:`agents.world_file`); without one they
are Pharmacy World's five buildings (``H`` House, ``C`` Clinic, ``B`` Bank, ``D`` Doctor's
office, ``P`` Pharmacy).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from importlib import resources
from pathlib import Path

from agents.text_files import read_text

__all__ = [
    "Building",
    "WorldMap",
    "BUILDING_LETTERS",
    "PHARMACY_PLACES",
    "default_map_path",
    "load_map",
    "parse_map",
]


class Building(IntEnum):
    """Pharmacy World's five buildings (its world file's places, in their order); the order is
    the order of the ``inside`` observation (1-based)."""

    HOUSE = 0
    CLINIC = 1
    BANK = 2
    DOCTORS_OFFICE = 3
    PHARMACY = 4

    @property
    def title(self) -> str:
        """The building's name as the action labels write it, e.g. ``Doctor's office``."""
        return BUILDING_TITLES[self]


BUILDING_TITLES = {
    Building.HOUSE: "House",
    Building.CLINIC: "Clinic",
    Building.BANK: "Bank",
    Building.DOCTORS_OFFICE: "Doctor's office",
    Building.PHARMACY: "Pharmacy",
}
BUILDING_LETTERS = {
    "H": Building.HOUSE,
    "C": Building.CLINIC,
    "B": Building.BANK,
    "D": Building.DOCTORS_OFFICE,
    "P": Building.PHARMACY,
}
OPEN, WALL = ".", "#"


PHARMACY_PLACES = (("H", "House"), ("C", "Clinic"), ("B", "Bank"), ("D", "Doctor's office"),
                   ("P", "Pharmacy"))
"""Pharmacy World's places as (letter, name), in :class:`Building` order."""


@dataclass(frozen=True)
class WorldMap:
    """A parsed map: its size, walls and where each place's door is."""

    width: int
    height: int
    walls: frozenset[tuple[int, int]]
    buildings: tuple[tuple[int, int], ...]
    """Door cell (x, y) of each place, indexed by the place's number (:class:`Building` for
    Pharmacy World)."""
    text: str
    """The map file's text, kept so that a policy or replay can record the exact layout."""
    letters: tuple[str, ...] = tuple(letter for letter, _ in PHARMACY_PLACES)
    """Each place's letter, by number."""

    def is_open(self, x: int, y: int) -> bool:
        """Whether the agent may stand on cell (x, y)."""
        return 0 <= x < self.width and 0 <= y < self.height and (x, y) not in self.walls

    def building_at(self, x: int, y: int) -> int | None:
        """The number of the place whose door is at (x, y), if any (a :class:`Building` for
        Pharmacy World's places)."""
        for number, cell in enumerate(self.buildings):
            if cell == (x, y):
                return number
        return None

    def rows(self) -> list[str]:
        """The grid as rows of map characters."""
        letters = dict(zip(self.buildings, self.letters, strict=True))
        return [
            "".join(letters.get((x, y), WALL if (x, y) in self.walls else OPEN)
                    for x in range(self.width))
            for y in range(self.height)
        ]


def default_map_path() -> Path:
    """The map of the paper's case study, shipped with the package."""
    return Path(str(resources.files("agents") / "data" / "pharmacy_world.map"))


def load_map(path: str | Path | None = None,
             places: Sequence[tuple[str, str]] = PHARMACY_PLACES) -> WorldMap:
    """Read and parse a map file (the default layout when ``path`` is None)."""
    path = Path(path) if path is not None else default_map_path()
    return parse_map(read_text(path), source=str(path), places=places)


def _is_comment(line: str) -> bool:
    return not line.strip() or line.startswith("# ")


def parse_map(text: str, source: str = "<map>",
              places: Sequence[tuple[str, str]] = PHARMACY_PLACES, start: int = 0,
              first_line: int = 1) -> WorldMap:
    """Parse a map's text; raise ``ValueError`` naming the line and column of any fault.

    ``places`` are the world's places as (letter, name), in their order (default: Pharmacy
    World's); every one must appear once and be reachable from place number ``start`` (the
    House). ``first_line`` is the line of the text's first line in ``source`` (a grid written
    inside a world file starts below its key).
    """
    letters = {letter: number for number, (letter, _) in enumerate(places)}
    names = [name for _, name in places]
    grid: list[tuple[int, str]] = [
        (number, line.rstrip("\r"))
        for number, line in enumerate(text.splitlines(), start=first_line)
        if not _is_comment(line.rstrip("\r"))
    ]
    if not grid:
        raise ValueError(f"{source}: the map has no rows")
    width = len(grid[0][1])
    walls: set[tuple[int, int]] = set()
    found: dict[int, tuple[int, int, int, int]] = {}
    for y, (line_number, row) in enumerate(grid):
        if len(row) != width:
            raise ValueError(
                f"{source}: line {line_number}: row has {len(row)} cells, expected {width} "
                f"like the first row (column {min(len(row), width) + 1} is where it differs)"
            )
        for x, char in enumerate(row):
            where = f"{source}: line {line_number}, column {x + 1}"
            if char == WALL:
                walls.add((x, y))
            elif char in letters:
                place = letters[char]
                if place in found:
                    first_row, first_col = found[place][2:]
                    raise ValueError(
                        f"{where}: {names[place]} ({char!r}) appears a second time; "
                        f"it is already at line {first_row}, column {first_col}"
                    )
                found[place] = (x, y, line_number, x + 1)
            elif char != OPEN:
                raise ValueError(
                    f"{where}: unknown character {char!r}; expected one of "
                    f"'.', '#', {', '.join(repr(k) for k in letters)}"
                )
    missing = [place for place in range(len(places)) if place not in found]
    if missing:
        listed = ", ".join(f"{names[p]} ({places[p][0]!r})" for p in missing)
        raise ValueError(f"{source}: the map has no {listed}; every place must appear once")
    world = WorldMap(
        width=width,
        height=len(grid),
        walls=frozenset(walls),
        buildings=tuple(found[p][:2] for p in range(len(places))),
        text=text,
        letters=tuple(letter for letter, _ in places),
    )
    reachable = _reachable_cells(world, world.buildings[start])
    for place in range(len(places)):
        x, y, line_number, column = found[place]
        if (x, y) not in reachable:
            raise ValueError(
                f"{source}: line {line_number}, column {column}: {names[place]} cannot be "
                f"reached from the {names[start]} (walls or the grid's edge cut it off)"
            )
    return world


def _reachable_cells(world: WorldMap, start: tuple[int, int]) -> set[tuple[int, int]]:
    seen = {start}
    queue = deque([start])
    while queue:
        x, y = queue.popleft()
        for dx, dy in ((0, -1), (0, 1), (1, 0), (-1, 0)):
            cell = (x + dx, y + dy)
            if cell not in seen and world.is_open(*cell):
                seen.add(cell)
                queue.append(cell)
    return seen
