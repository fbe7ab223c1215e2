"""Stories as people write them: free text -> events -> plot graph -> clean corpus (paper 4.1).

The pipeline of Li et al. (2012, 2013) as the paper uses it, one module a stage:
reading the stories (``reading``), the sentences' language features (``parsing``),
sentences clustered into events (``clustering``, its constants ``clustering_config``, its
points ``sentence_space``, ``naming``), the events' order, exclusions and optional events
learned into a plot graph (``ordering``, its constants ``ordering_config``) and the clean
corpus the graph allows (``learned_graph``, drawn by ``drawing``), the learned events
matched onto the agent's actions (``action_matching``, with the world's rules in
``world_needs``), what the result would make the agent do (``agent_check``), and all of it
in one run (``pipeline``; what it learned, ``learned_stories``) with its folder and report
(``output_folder``, ``report``; ``cli`` for ``quixote stories learn``). ``written`` and
``events`` hold the data that passes between the stages; ``known_events`` makes a
clustering of a corpus whose events are known.
"""
