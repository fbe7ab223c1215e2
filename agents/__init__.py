"""Agents: the world (a world file; Pharmacy World by default), the stories, the trajectory
tree, the story-derived reward, Q-learning, and the agents (the study's three: Quixote, the
naive baseline, the scripted human; and the locality agent, Quixote's reward plus a cost for
interleaving errands).

First stage of the pipeline: stories -> trajectory tree -> reward -> Q-learning -> policies.
Each name is imported from its own module (``agents.world_file.load_world``,
``agents.env.PharmacyWorldEnv``, ``agents.rules.Action``), so importing one module loads
only what that module needs. Nothing runs on import: the Gymnasium environment is
registered when asked (:func:`agents.env.register_environment`).
"""

__all__: list[str] = []
