"""The layout of Pharmacy World, read from a text map a researcher can redraw.

The map file is a grid of characters, one per cell (see ``agents/data/pharmacy_world.map``):
``.`` open ground, ``#`` a wall, and one letter per building (``H`` House, ``C`` Clinic,
``B`` Bank, ``D`` Doctor's office, ``P`` Pharmacy) marking the cell in front of its door.
Lines that start with ``# `` (hash and space) or are empty are comments.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from enum import IntEnum
from importlib import resources
from pathlib import Path

from agents.text_files import read_text

__all__ = [
    "Building",
    "WorldMap",
    "BUILDING_LETTERS",
    "default_map_path",
    "load_map",
    "parse_map",
]


class Building(IntEnum):
    """The five buildings; the order is the order of the ``inside`` observation (1-based)."""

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


@dataclass(frozen=True)
class WorldMap:
    """A parsed map: its size, walls and where each building's door is."""

    width: int
    height: int
    walls: frozenset[tuple[int, int]]
    buildings: tuple[tuple[int, int], ...]
    """Door cell (x, y) of each building, indexed by :class:`Building`."""
    text: str
    """The map file's text, kept so that a policy or replay can record the exact layout."""

    def is_open(self, x: int, y: int) -> bool:
        """Whether the agent may stand on cell (x, y)."""
        return 0 <= x < self.width and 0 <= y < self.height and (x, y) not in self.walls

    def building_at(self, x: int, y: int) -> Building | None:
        """The building whose door is at (x, y), if any."""
        for building in Building:
            if self.buildings[building] == (x, y):
                return building
        return None

    def rows(self) -> list[str]:
        """The grid as rows of map characters."""
        letters = {cell: letter for letter, b in BUILDING_LETTERS.items()
                   for cell in [self.buildings[b]]}
        return [
            "".join(letters.get((x, y), WALL if (x, y) in self.walls else OPEN)
                    for x in range(self.width))
            for y in range(self.height)
        ]


def default_map_path() -> Path:
    """The map of the paper's case study, shipped with the package."""
    return Path(str(resources.files("agents") / "data" / "pharmacy_world.map"))


def load_map(path: str | Path | None = None) -> WorldMap:
    """Read and parse a map file (the default layout when ``path`` is None)."""
    path = Path(path) if path is not None else default_map_path()
    return parse_map(read_text(path), source=str(path))


def _is_comment(line: str) -> bool:
    return not line.strip() or line.startswith("# ")


def parse_map(text: str, source: str = "<map>") -> WorldMap:
    """Parse a map's text; raise ``ValueError`` naming the line and column of any fault."""
    grid: list[tuple[int, str]] = [
        (number, line.rstrip("\r"))
        for number, line in enumerate(text.splitlines(), start=1)
        if not _is_comment(line.rstrip("\r"))
    ]
    if not grid:
        raise ValueError(f"{source}: the map has no rows")
    width = len(grid[0][1])
    walls: set[tuple[int, int]] = set()
    found: dict[Building, tuple[int, int, int, int]] = {}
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
            elif char in BUILDING_LETTERS:
                building = BUILDING_LETTERS[char]
                if building in found:
                    first_line, first_col = found[building][2:]
                    raise ValueError(
                        f"{where}: {building.title} ({char!r}) appears a second time; "
                        f"it is already at line {first_line}, column {first_col}"
                    )
                found[building] = (x, y, line_number, x + 1)
            elif char != OPEN:
                raise ValueError(
                    f"{where}: unknown character {char!r}; expected one of "
                    f"'.', '#', {', '.join(repr(k) for k in BUILDING_LETTERS)}"
                )
    missing = [b for b in Building if b not in found]
    if missing:
        names = ", ".join(f"{b.title} ({_letter(b)!r})" for b in missing)
        raise ValueError(f"{source}: the map has no {names}; every building must appear once")
    world = WorldMap(
        width=width,
        height=len(grid),
        walls=frozenset(walls),
        buildings=tuple(found[b][:2] for b in Building),
        text=text,
    )
    reachable = _reachable_cells(world, world.buildings[Building.HOUSE])
    for building in Building:
        x, y, line_number, column = found[building]
        if (x, y) not in reachable:
            raise ValueError(
                f"{source}: line {line_number}, column {column}: {building.title} cannot be "
                f"reached from the House (walls or the grid's edge cut it off)"
            )
    return world


def _letter(building: Building) -> str:
    return next(k for k, v in BUILDING_LETTERS.items() if v == building)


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
