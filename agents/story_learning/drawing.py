"""A picture of a learned plot graph: layered left to right by precedence.

Events are boxes (an optional event's box is dashed and says so; a node told in too few
stories to place is grey and says so), precedence links are arrows
(the transitive reduction), mutual exclusions are dashed red lines. A node's layer is the
length of the longest precedence path that reaches it; within a layer, nodes are ordered by
the mean height of their predecessors (one barycentre sweep), then by first appearance. A
character of an event's name that the font cannot draw (an emoji) is spelled by its Unicode
name (:func:`spelled_out`).
"""

from __future__ import annotations

import io
import textwrap
import unicodedata
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

from agents.story_learning.learned_graph import LearnedPlotGraph

__all__ = ["GraphOutline", "draw_outline", "draw_plot_graph", "draw_plot_graph_formats",
           "layers", "spelled_out"]

FORMATS = ("png", "svg")
DPI = 110
"""The PNG's resolution (the SVG's sizes are the same in inches)."""


@dataclass(frozen=True)
class GraphOutline:
    """What the picture of a plot graph shows, and nothing else (small to send to a drawing
    process, where the graph with its clustering and corpus is not)."""

    names: tuple[str, ...]
    """The nodes, in the graph's order."""
    precedence: frozenset[tuple[str, str]]
    optional: frozenset[str]
    rare: dict[str, int]
    excluded_pairs: tuple[tuple[str, str], ...]
    stories: int
    """Stories kept and dropped."""

    @classmethod
    def of(cls, graph: LearnedPlotGraph) -> GraphOutline:
        return cls(tuple(n.name for n in graph.nodes), graph.precedence, graph.optional,
                   dict(graph.rare), tuple(graph.excluded_pairs()),
                   len(graph.kept) + len(graph.dropped))


def layers(nodes: list[str], edges: frozenset[tuple[str, str]]) -> dict[str, int]:
    """Node -> its layer: 0 for a node with no predecessor, else 1 + the deepest one's."""
    predecessors: dict[str, list[str]] = {n: [] for n in nodes}
    for a, b in edges:
        predecessors[b].append(a)
    layer: dict[str, int] = {}

    def depth(node: str) -> int:
        if node not in layer:
            layer[node] = 0  # a cycle cannot occur: the links are acyclic
            layer[node] = 1 + max((depth(p) for p in predecessors[node]), default=-1)
        return layer[node]

    for node in nodes:
        depth(node)
    return layer


def draw_plot_graph(graph: LearnedPlotGraph, fmt: str = "svg") -> bytes:
    """The graph as PNG or SVG bytes."""
    return draw_plot_graph_formats(graph, (fmt,))[fmt]


def draw_plot_graph_formats(graph: LearnedPlotGraph, formats=FORMATS) -> dict[str, bytes]:
    """The graph drawn once and saved in each of ``formats`` (``png``, ``svg``): format ->
    bytes (:func:`draw_outline` of its outline)."""
    return draw_outline(GraphOutline.of(graph), formats)


def spelled_out(text: str, has_glyph: Callable[[int], bool]) -> str:
    """``text`` with each character the picture's font has no glyph for (``has_glyph`` of its
    code point false) spelled by its Unicode name, and an invisible one (a variation selector,
    a zero-width joiner) left out: a font draws an empty box for either. An event named from
    emoji, "🏥 2", is drawn "[hospital] 2"."""
    out = []
    for char in text:
        if char.isspace() or has_glyph(ord(char)):
            out.append(char)
        elif unicodedata.category(char) not in ("Mn", "Me", "Cf"):
            out.append(f"[{unicodedata.name(char, 'symbol').lower()}]")
    return "".join(out)


@lru_cache(maxsize=4)
def _glyphs(font_path: str) -> frozenset[int]:
    """The code points the font file at ``font_path`` has glyphs for, read once per file."""
    from matplotlib.ft2font import FT2Font  # matplotlib is loaded only to draw

    return frozenset(FT2Font(font_path).get_charmap())


def draw_outline(graph: GraphOutline, formats=FORMATS) -> dict[str, bytes]:
    """The outlined graph drawn once and saved in each of ``formats``: format -> bytes.

    The boxes and arrows are added as plain artists (the axes' limits are set here, so
    matplotlib need not grow them patch by patch), and an arrow is drawn from box edge to box
    edge as placed (no shrinking, which clips every curve against circles): with a hundred
    events and as many links, that halves the drawing's time."""
    for fmt in formats:
        if fmt not in FORMATS:
            raise ValueError(f"picture format {fmt!r}; expected 'png' or 'svg'")
    import matplotlib
    from matplotlib import font_manager
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure  # not pyplot: no global figure, no backend switch
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    glyphs = _glyphs(font_manager.findfont(font_manager.FontProperties()))

    names = list(graph.names)
    layer = layers(names, graph.precedence)
    columns: dict[int, list[str]] = {}
    for name in names:
        columns.setdefault(layer[name], []).append(name)
    y: dict[str, float] = {}
    predecessors: dict[str, list[str]] = {n: [] for n in names}
    for a, b in graph.precedence:
        predecessors[b].append(a)
    for col in sorted(columns):
        members = columns[col]
        if col:
            def height(n: str) -> float:
                ys = [y[p] for p in predecessors[n] if p in y]
                return sum(ys) / len(ys) if ys else 0.0
            members.sort(key=height)
        for i, name in enumerate(members):
            y[name] = i - (len(members) - 1) / 2
    x = {n: layer[n] * 3.0 for n in names}
    tallest = max(len(m) for m in columns.values())
    width = max(6.0, 2.2 * (max(columns) + 1))
    height = max(3.0, 1.0 * tallest + 1.5)
    fig = Figure(figsize=(width, height))
    ax = fig.subplots()
    box_w, box_h = 2.3, 0.62
    for name in names:
        label = "\n".join(textwrap.wrap(spelled_out(name, glyphs.__contains__), 18))
        rare = name in graph.rare
        if name in graph.optional:
            label += "\n(optional)"
        elif rare:
            n = graph.rare[name]
            label += f"\n(in {n} stor{'y' if n == 1 else 'ies'}: unplaced)"
        patch = FancyBboxPatch((x[name] - box_w / 2, y[name] - box_h / 2), box_w,
                               box_h, boxstyle="round,pad=0.02",
                               linestyle="--" if name in graph.optional else "-",
                               facecolor="#f2f2f2" if rare else "#eef3fb",
                               edgecolor="#999999" if rare else "#2f4b7c", linewidth=1.2)
        ax.add_artist(patch)
        ax.text(x[name], y[name], label, ha="center", va="center", fontsize=7.5)
    for a, b in sorted(graph.precedence):
        ax.add_artist(FancyArrowPatch((x[a] + box_w / 2, y[a]), (x[b] - box_w / 2, y[b]),
                                      arrowstyle="-|>", mutation_scale=10, color="#444444",
                                      linewidth=0.9, connectionstyle="arc3,rad=0.05",
                                      shrinkA=0, shrinkB=0))
    for a, b in graph.excluded_pairs:
        # Bowed, so that a line between far layers passes round the boxes between them.
        ax.add_artist(FancyArrowPatch((x[a], y[a]), (x[b], y[b]), arrowstyle="-",
                                      linestyle=(0, (4, 3)), color="#c0392b", linewidth=1.0,
                                      connectionstyle="arc3,rad=0.35", zorder=0.5,
                                      shrinkA=0, shrinkB=0))
    ax.plot([], [], color="#444444", label="precedes")
    ax.plot([], [], linestyle=(0, (4, 3)), color="#c0392b", label="exclude each other")
    ax.legend(loc="upper left", fontsize=7, frameon=False, bbox_to_anchor=(0, 1.02))
    ax.set_xlim(-box_w, max(x.values(), default=0) + box_w)
    ys = list(y.values()) or [0.0]
    ax.set_ylim(max(ys) + 1.0, min(ys) - 1.0)
    ax.set_axis_off()
    ax.set_title(f"Plot graph learned from {graph.stories} stories ({len(names)} events)",
                 fontsize=9)
    # The tight box once, not once per format: bbox_inches="tight" lays every text out again.
    fig.set_dpi(DPI)
    tight = fig.get_tightbbox(FigureCanvasAgg(fig).get_renderer()).padded(
        matplotlib.rcParams["savefig.pad_inches"])
    pictures = {}
    with matplotlib.rc_context({"svg.hashsalt": "quixote", "svg.fonttype": "path"}):
        for fmt in formats:
            buffer = io.BytesIO()
            fig.savefig(buffer, format=fmt, dpi=DPI, bbox_inches=tight,
                        metadata={"Date": None} if fmt == "svg" else {})
            pictures[fmt] = buffer.getvalue()
    return pictures
