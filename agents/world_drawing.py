"""One drawing of a world, shared by the environment, ``quixote world --png`` and the replay
renderers (frames, GIFs, storyboards): the map, its places named in their colours (the world
file's), the agent, what it carries, and a caption."""

from __future__ import annotations

import numpy as np

from agents.rules import as_world
from agents.world import World
from agents.world_map import Building, WorldMap

__all__ = ["BUILDING_COLOURS", "PALETTE", "WorldFigure", "draw_world_image", "save_map_png"]

PALETTE = ("#e07a5f", "#81b29a", "#f2cc8f", "#3d85c6", "#b07cc6", "#f4a261", "#8ecae6",
           "#c9ada7")
"""Colours of places whose world file gives none, by place number (Pharmacy World's five
first)."""
BUILDING_COLOURS = {building: PALETTE[building] for building in Building}
"""Pharmacy World's colours (its world file's), by :class:`~agents.world_map.Building`."""
_GROUND, _WALL, _GRIDLINE, _AGENT = "#f4f1ea", "#5b5b5b", "#d8d2c4", "#222222"
_MARGIN, _CAPTION_BAND, _INVENTORY_BAND = 0.12, 0.75, 1.15
"""Space around the grid, in cells: at the sides, above it (caption), below it (inventory)."""


class WorldFigure:
    """A matplotlib figure of one map, drawn once; :meth:`show` moves the agent and captions.

    Drawing the static map once and updating a handful of artists per frame keeps a whole
    replay's frames fast.
    """

    def __init__(self, world: World | WorldMap, *, cell_inches: float = 0.62,
                 dpi: int = 90) -> None:
        # matplotlib only when a picture is drawn
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle, Rectangle

        self.world = world = as_world(world)
        w, h = world.width, world.height
        # The axes fill the figure and the figure has the data's aspect ratio, so nothing is
        # clipped: a margin of _MARGIN cells at the sides, the caption band above the grid
        # and the two inventory lines below it.
        left, right = -0.5 - _MARGIN, w - 0.5 + _MARGIN
        top, bottom = -0.5 - _CAPTION_BAND, h - 0.5 + _INVENTORY_BAND
        self.figure = Figure(figsize=((right - left) * cell_inches, (bottom - top) * cell_inches),
                             dpi=dpi)
        ax = self.figure.add_axes((0.0, 0.0, 1.0, 1.0))
        self.axes = ax
        ax.set_xlim(left, right)
        ax.set_ylim(bottom, top)  # y down like the map
        ax.set_aspect("equal")
        ax.axis("off")
        ax.add_patch(Rectangle((-0.5, -0.5), w, h, facecolor=_GROUND, edgecolor=_GRIDLINE))
        for x in range(w + 1):
            ax.plot([x - 0.5, x - 0.5], [-0.5, h - 0.5], color=_GRIDLINE, lw=0.6)
        for y in range(h + 1):
            ax.plot([-0.5, w - 0.5], [y - 0.5, y - 0.5], color=_GRIDLINE, lw=0.6)
        for x, y in world.walls:
            ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, facecolor=_WALL))
        self._building_patches = {}
        for building, place in enumerate(world.rules.places):
            bx, by = world.buildings[building]
            colour = place.colour or PALETTE[building % len(PALETTE)]
            patch = Rectangle((bx - 0.46, by - 0.46), 0.92, 0.92,
                              facecolor=colour, edgecolor="#333333", lw=1.0)
            ax.add_patch(patch)
            self._building_patches[building] = patch
            name = place.name.replace(" ", "\n", 1) if len(place.name) > 9 else place.name
            ax.text(bx, by - 0.08, name, ha="center", va="center", fontsize=6.5,
                    color="#1b1b1b", weight="bold")
        self._agent = Circle((0, 0), 0.28, facecolor=_AGENT, edgecolor="white", lw=1.5, zorder=5)
        ax.add_patch(self._agent)
        caption_y = -0.5 - _CAPTION_BAND / 2
        self._caption = ax.text(-0.45, caption_y, "", ha="left", va="center", fontsize=10,
                                weight="bold", color="#1b1b1b")
        self._step = ax.text(w - 0.55, caption_y, "", ha="right", va="center", fontsize=8,
                             color="#555555")
        self._inventory = ax.text(-0.45, h - 0.5 + 0.15, "", ha="left", va="top", fontsize=8.5,
                                  color="#1b1b1b", linespacing=1.5)

    def show(self, state, caption: str = "", step_text: str = "") -> None:
        """Place the agent for ``state`` and set the caption, step counter and inventory."""
        for building, patch in self._building_patches.items():
            patch.set_linewidth(3.0 if state is not None and state.inside == building else 1.0)
        if state is None:
            self._agent.set_visible(False)
            self._inventory.set_text("")
        else:
            self._agent.set_visible(True)
            inside = state.inside >= 0
            at_door = not inside and self.world.building_at(state.x, state.y) is not None
            # On a building's cell the agent moves to a corner, so the name stays legible:
            # small in the lower right when inside, larger in the lower left at the door.
            if inside:
                centre, radius = (state.x + 0.27, state.y + 0.27), 0.15
            elif at_door:
                centre, radius = (state.x - 0.24, state.y + 0.24), 0.2
            else:
                centre, radius = (state.x, state.y), 0.28
            self._agent.center = centre
            self._agent.set_radius(radius)
            where = (f"inside the {self.world.place_names[state.inside]}" if inside
                     else f"outside at ({state.x}, {state.y})")
            self._inventory.set_text(f"Where: {where}\nCarrying: "
                                     f"{self.world.inventory_text(state)}")
        self._caption.set_text(caption)
        self._step.set_text(step_text)

    def to_array(self) -> np.ndarray:
        """The current frame as an RGB ``uint8`` array ``[height, width, 3]``."""
        # matplotlib only when a picture is drawn
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        canvas = self.figure.canvas
        if not isinstance(canvas, FigureCanvasAgg):
            canvas = FigureCanvasAgg(self.figure)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    def save(self, path, **kwargs) -> None:
        """Write the current frame (PNG, SVG, ... by the file's suffix)."""
        self.figure.savefig(path, **kwargs)


def draw_world_image(world: World | WorldMap, state, caption: str = "") -> np.ndarray:
    """One RGB frame of ``world`` with the agent in ``state``."""
    figure = WorldFigure(world)
    figure.show(state, caption)
    return figure.to_array()


def save_map_png(world: World | WorldMap, path) -> None:
    """A picture of the map alone (no agent)."""
    figure = WorldFigure(world)
    figure.show(None, figure.world.name)
    figure.save(path)
