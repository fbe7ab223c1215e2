"""Stories as people write them: free text -> events -> plot graph -> clean corpus (paper 4.1).

The pipeline of Li et al. (2012, 2013) as the paper uses it, one module a stage:
reading the stories (``reading``), the sentences' language features (``parsing``),
sentences clustered into events (``clustering``, ``naming``), the events' order, exclusions
and optional events learned into a plot graph (``ordering``), the clean corpus the graph
allows, and the learned events matched onto the agent's actions. ``written`` and ``events``
hold the data that passes between the stages.
"""
