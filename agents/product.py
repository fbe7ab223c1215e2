"""The MDP an agent learns on, compiled to arrays over its reachable states.

For Quixote the state is the pair (world state, tree node) (paper 4.3): the tree tracks the
story's progress, so a repeatable action cannot be farmed. For the baseline the state is the
world state alone. Both are a :class:`ProductMDP` with the same array layout as
:class:`~agents.world_tables.WorldTables` (``[state, action, outcome]``), so one learner and
one solver serve both.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numba
import numpy as np

from agents.mapping import EventMapping, TriggerCodes
from agents.reward import NaiveReward, StoryReward, advance_story, node_triggers
from agents.tree import TrajectoryTree
from agents.world_tables import FAILURE, SUCCESS, WorldTables

__all__ = ["ProductMDP", "compile_naive_product", "compile_story_product", "story_value_bound",
           "world_triggers"]


@dataclass(frozen=True, eq=False)
class ProductMDP:
    """Arrays of an MDP over reachable states; state 0 is the start."""

    world: WorldTables
    tree: TrajectoryTree | None
    world_state: np.ndarray
    """int32 ``[P]``: the world state of each state."""
    node: np.ndarray
    """int32 ``[P]``: the tree node of each state (0, the root, for the baseline)."""
    next_state: np.ndarray
    """int32 ``[P, A, 2]``."""
    reward: np.ndarray
    """float64 ``[P, A, 2]``."""
    probability: np.ndarray
    """float64 ``[P, A, 2]``."""
    mask: np.ndarray
    """bool ``[P, A]``."""
    examination: np.ndarray
    """bool ``[P, A]``."""
    terminal: np.ndarray
    """bool ``[P]``."""
    value_bound: np.ndarray | None = field(default=None)
    """float64 ``[P]``: an upper bound on the return still to come from each state (the most
    reward the story, or the goal, can still pay, every step cost ignored); 0 in terminal
    states. Optimistic Q-learning starts from it."""

    @property
    def n_states(self) -> int:
        """Number of reachable states."""
        return len(self.world_state)


def world_triggers(world: WorldTables) -> tuple[np.ndarray, list[tuple[int, ...]]]:
    """int32 ``[S, A, 2]`` sequence ids, and the trigger sequences they stand for.

    The trigger of an action is the action at its place (the building entered, for
    ``Go inside``); an examination adds its outcome.
    """
    codes = TriggerCodes.of(world.world)
    sequences: dict[tuple[int, ...], int] = {(): 0}
    ids = np.zeros(world.next_state.shape, dtype=np.int32)
    for s, state in enumerate(world.states):
        for a in np.flatnonzero(world.mask[s]):
            base = (codes.action(int(a), world.world.action_place(state, int(a))),)
            for slot in (SUCCESS, FAILURE):
                seq = (base + (codes.outcome(int(a), slot),) if world.examination[s, a]
                       else base)
                ids[s, a, slot] = sequences.setdefault(seq, len(sequences))
    return ids, list(sequences)


def compile_story_product(
    world: WorldTables,
    tree: TrajectoryTree,
    mapping: EventMapping,
    reward: StoryReward = StoryReward(),
    interrupting: Sequence[bool] | None = None,
    triggers: tuple[np.ndarray, list[tuple[int, ...]]] | None = None,
) -> ProductMDP:
    """Quixote's MDP: reachable (world state, tree node) pairs with the story reward.

    With ``interrupting`` (the nodes that start a new errand while another is unfinished,
    from :func:`agents.locality.interrupting_nodes`) and a
    :class:`~agents.reward.LocalityReward`, the locality agent's MDP: the same states.
    ``triggers`` is ``world_triggers(world)`` when the caller has it already (it depends on
    the world alone, so compiling many trees on one world needs it once).
    """
    if mapping.codes != TriggerCodes.of(world.world):
        raise ValueError(f"the mapping was read for another world than "
                         f"{world.world.name}; load it with that world "
                         f"(agents.mapping.load_mapping(path, world))")
    seq_ids, sequences = triggers if triggers is not None else world_triggers(world)
    triggers = node_triggers(tree, mapping)
    n_nodes = len(tree.events)
    # The rule of agents.reward, tabulated per (node, trigger sequence): a few thousand calls.
    next_node = np.zeros((n_nodes, len(sequences)), dtype=np.int32)
    paid = np.zeros((n_nodes, len(sequences)))
    for node in range(n_nodes):
        for k, seq in enumerate(sequences):
            next_node[node, k], paid[node, k] = advance_story(tree, triggers, node, seq, reward,
                                                              interrupting)
    ws, nodes, nxt, rew = _explore_product(world.next_state, world.mask, world.terminal,
                                          seq_ids, next_node, paid)
    bound = story_value_bound(next_node, paid)
    return ProductMDP(
        world=world,
        tree=tree,
        world_state=ws,
        node=nodes,
        next_state=nxt,
        reward=rew,
        probability=world.probability[ws],
        mask=world.mask[ws],
        examination=world.examination[ws],
        terminal=world.terminal[ws],
        value_bound=np.where(world.terminal[ws], 0.0, bound[nodes]),
    )


def story_value_bound(next_node: np.ndarray, paid: np.ndarray) -> np.ndarray:
    """float64 ``[nodes]``: the most story reward still to be paid below each tree node.

    ``next_node[n, k]`` and ``paid[n, k]`` are the rule of :mod:`agents.reward` tabulated per
    node and trigger sequence. Children are numbered after their parents, so one sweep from
    the last node to the root is exact.
    """
    bound = np.zeros(next_node.shape[0])
    for n in range(next_node.shape[0] - 1, -1, -1):
        moves = next_node[n] != n
        if moves.any():
            bound[n] = max(0.0, float((paid[n, moves] + bound[next_node[n, moves]]).max()))
    return bound


def compile_naive_product(world: WorldTables, reward: NaiveReward = NaiveReward()) -> ProductMDP:
    """The baseline's MDP: the world alone with the naive reward."""
    n = world.n_states
    return ProductMDP(
        world=world,
        tree=None,
        world_state=np.arange(n, dtype=np.int32),
        node=np.zeros(n, dtype=np.int32),
        next_state=world.next_state,
        reward=world.naive_reward(reward.goal_strong, reward.goal_weak, reward.step_reward),
        probability=world.probability,
        mask=world.mask,
        examination=world.examination,
        terminal=world.terminal,
        value_bound=np.where(world.terminal, 0.0,
                             max(reward.goal_strong, reward.goal_weak, 0.0)),
    )


@numba.njit(cache=True)
def _explore_product(w_next, w_mask, w_terminal, seq_ids, next_node, paid):
    """Breadth-first search over (world state, node) pairs from (0, 0)."""
    n_world, n_actions, _ = w_next.shape
    n_nodes = next_node.shape[0]
    index = np.full(n_world * n_nodes, -1, dtype=np.int64)
    capacity = 1 << 16
    ws = np.empty(capacity, dtype=np.int32)
    nodes = np.empty(capacity, dtype=np.int32)
    nxt = np.empty((capacity, n_actions, 2), dtype=np.int32)
    rew = np.zeros((capacity, n_actions, 2))
    index[0] = 0
    ws[0], nodes[0] = 0, 0
    count, head = 1, 0
    while head < count:
        w, n = ws[head], nodes[head]
        for a in range(n_actions):
            for o in range(2):
                if not w_mask[w, a] or w_terminal[w]:
                    nxt[head, a, o] = head
                    rew[head, a, o] = 0.0
                    continue
                k = seq_ids[w, a, o]
                w2, n2 = w_next[w, a, o], next_node[n, k]
                key = w2 * n_nodes + n2
                if index[key] < 0:
                    if count == capacity:
                        capacity *= 2
                        ws = _grow1(ws, capacity)
                        nodes = _grow1(nodes, capacity)
                        nxt = _grow3i(nxt, capacity)
                        rew = _grow3f(rew, capacity)
                    index[key] = count
                    ws[count], nodes[count] = w2, n2
                    count += 1
                nxt[head, a, o] = index[key]
                rew[head, a, o] = paid[n, k]
        head += 1
    return ws[:count].copy(), nodes[:count].copy(), nxt[:count].copy(), rew[:count].copy()


@numba.njit(cache=True)
def _grow1(a, capacity):
    out = np.empty(capacity, dtype=a.dtype)
    out[: len(a)] = a
    return out


@numba.njit(cache=True)
def _grow3i(a, capacity):
    out = np.empty((capacity, a.shape[1], a.shape[2]), dtype=a.dtype)
    out[: a.shape[0]] = a
    return out


@numba.njit(cache=True)
def _grow3f(a, capacity):
    out = np.zeros((capacity, a.shape[1], a.shape[2]), dtype=a.dtype)
    out[: a.shape[0]] = a
    return out
