"""One drawing of Pharmacy World, shared by the environment, ``quixote world --png`` and the
replay renderers (frames, GIFs, storyboards): the map, the five buildings named, the agent,
what it carries, and a caption."""

from __future__ import annotations

import numpy as np

from agents.rules import WorldState, inventory_text
from agents.world_map import Building, WorldMap

__all__ = ["BUILDING_COLOURS", "WorldFigure", "draw_world_image", "save_map_png"]

BUILDING_COLOURS = {
    Building.HOUSE: "#e07a5f",
    Building.CLINIC: "#81b29a",
    Building.BANK: "#f2cc8f",
    Building.DOCTORS_OFFICE: "#3d85c6",
    Building.PHARMACY: "#b07cc6",
}
_GROUND, _WALL, _GRIDLINE, _AGENT = "#f4f1ea", "#5b5b5b", "#d8d2c4", "#222222"


class WorldFigure:
    """A matplotlib figure of one map, drawn once; :meth:`show` moves the agent and captions.

    Drawing the static map once and updating a handful of artists per frame keeps a whole
    replay's frames fast.
    """

    def __init__(self, world: WorldMap, *, cell_inches: float = 0.62, dpi: int = 90) -> None:
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle, Rectangle

        self.world = world
        w, h = world.width, world.height
        self.figure = Figure(figsize=(w * cell_inches, (h + 2.2) * cell_inches), dpi=dpi)
        ax = self.figure.add_axes((0.02, 0.02, 0.96, 0.96))
        self.axes = ax
        ax.set_xlim(-0.5, w - 0.5)
        ax.set_ylim(h + 1.7, -1.0)  # y down like the map; room for the caption and inventory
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
        for building in Building:
            bx, by = world.buildings[building]
            patch = Rectangle((bx - 0.46, by - 0.46), 0.92, 0.92, facecolor=BUILDING_COLOURS[building],
                              edgecolor="#333333", lw=1.0)
            ax.add_patch(patch)
            self._building_patches[building] = patch
            name = building.title.replace("Doctor's office", "Doctor's\noffice")
            ax.text(bx, by, name, ha="center", va="center", fontsize=6.5, color="#1b1b1b",
                    weight="bold")
        self._agent = Circle((0, 0), 0.28, facecolor=_AGENT, edgecolor="white", lw=1.5, zorder=5)
        ax.add_patch(self._agent)
        self._caption = ax.text(-0.4, -0.75, "", ha="left", va="center", fontsize=10,
                                weight="bold", color="#1b1b1b")
        self._step = ax.text(w - 0.6, -0.75, "", ha="right", va="center", fontsize=8,
                             color="#555555")
        self._inventory = ax.text(-0.4, h + 0.25, "", ha="left", va="top", fontsize=8.5,
                                  color="#1b1b1b", linespacing=1.5)

    def show(self, state: WorldState | None, caption: str = "", step_text: str = "") -> None:
        """Place the agent for ``state`` and set the caption, step counter and inventory."""
        for building, patch in self._building_patches.items():
            patch.set_linewidth(3.0 if state is not None and state.inside == building else 1.0)
        if state is None:
            self._agent.set_visible(False)
            self._inventory.set_text("")
        else:
            self._agent.set_visible(True)
            inside = state.inside >= 0
            # Inside a building the agent shrinks into its corner, so the name stays legible.
            self._agent.center = (state.x + 0.3, state.y + 0.3) if inside else (state.x, state.y)
            self._agent.set_radius(0.16 if inside else 0.28)
            where = (f"inside the {Building(state.inside).title}" if inside
                     else f"outside at ({state.x}, {state.y})")
            self._inventory.set_text(f"Where: {where}\nCarrying: {inventory_text(state)}")
        self._caption.set_text(caption)
        self._step.set_text(step_text)

    def to_array(self) -> np.ndarray:
        """The current frame as an RGB ``uint8`` array ``[height, width, 3]``."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        canvas = self.figure.canvas
        if not isinstance(canvas, FigureCanvasAgg):
            canvas = FigureCanvasAgg(self.figure)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    def save(self, path, **kwargs) -> None:
        """Write the current frame (PNG, SVG, ... by the file's suffix)."""
        self.figure.savefig(path, **kwargs)


def draw_world_image(world: WorldMap, state: WorldState | None, caption: str = "") -> np.ndarray:
    """One RGB frame of ``world`` with the agent in ``state``."""
    figure = WorldFigure(world)
    figure.show(state, caption)
    return figure.to_array()


def save_map_png(world: WorldMap, path) -> None:
    """A picture of the map alone (no agent)."""
    figure = WorldFigure(world)
    figure.show(None, "Pharmacy World")
    figure.save(path)
