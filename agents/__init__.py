"""Agents: the world (a world file; Pharmacy World by default), the stories, the trajectory
tree, the story-derived reward, Q-learning, and the agents (the study's three: Quixote, the
naive baseline, the scripted human; and the locality agent, Quixote's reward plus a cost for
interleaving errands).

First stage of the pipeline: stories -> trajectory tree -> reward -> Q-learning -> policies.
Importing this package registers ``PharmacyWorld-v0`` with Gymnasium (the one piece of work
done at import, by Gymnasium's convention); nothing else runs until called.
"""

from gymnasium.envs.registration import register as _register
from gymnasium.envs.registration import registry as _registry

from agents.conditions import Condition, parse_condition
from agents.env import DEFAULT_STEP_LIMIT, PharmacyWorldEnv
from agents.rules import Action, Drug, Request, WorldState, action_label
from agents.world import World
from agents.world_file import WorldFileError, load_world
from agents.world_map import Building, WorldMap, load_map, parse_map
from agents.world_tables import WorldTables, compile_world

__all__ = [
    "Action",
    "Building",
    "Condition",
    "DEFAULT_STEP_LIMIT",
    "Drug",
    "PharmacyWorldEnv",
    "Request",
    "World",
    "WorldFileError",
    "WorldMap",
    "WorldState",
    "WorldTables",
    "action_label",
    "compile_world",
    "load_map",
    "load_world",
    "parse_condition",
    "parse_map",
]

ENV_ID = "PharmacyWorld-v0"

if ENV_ID not in _registry:
    _register(id=ENV_ID, entry_point="agents.env:PharmacyWorldEnv",
              max_episode_steps=None, disable_env_checker=False)
