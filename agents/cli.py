"""Subcommands of ``quixote`` contributed by the ``agents`` package."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add this package's subcommands to the ``quixote`` parser."""
    world = subparsers.add_parser(
        "world", help="print the map, its legend and the action table",
        description="Print Pharmacy World's map, its legend and the action table.",
    )
    world.add_argument("--map", metavar="FILE", help="a map file (default: the paper's layout)")
    world.add_argument("--png", metavar="FILE", help="also write a picture of the map")
    world.set_defaults(handler=_world)


def _world(args: argparse.Namespace) -> int:
    from agents.rules import Action, action_label, actions_at
    from agents.world_map import BUILDING_LETTERS, Building, load_map

    world = load_map(args.map)
    print(f"Pharmacy World, {world.width} x {world.height} (x to the right, y down)\n")
    for y, row in enumerate(world.rows()):
        print(f"  {y:>2} {row}")
    print("\nLegend: . open ground   # wall")
    for letter, building in BUILDING_LETTERS.items():
        x, y = world.buildings[building]
        print(f"  {letter}  {building.title:<16} door at ({x}, {y})")
    print("\nActions:")
    places = [("outside", None), *((b.title, b) for b in Building)]
    for where, place in places:
        labels = []
        for action in actions_at(place):
            if action == Action.GO_INSIDE:
                labels.append("Go inside <building>")
            else:
                labels.append(action_label(action, place))
        print(f"  {where:<16} {', '.join(labels)}")
    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        from agents.world_drawing import save_map_png

        save_map_png(world, args.png)
        print(f"\nwrote {args.png}")
    return 0
