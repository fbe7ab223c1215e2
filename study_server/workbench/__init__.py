"""The workbench: stories become an agent in the browser, with what it will do shown live.

Behind the researcher's token (``/researcher/workbench``) and on the command line
(``quixote workbench ...``), over the study's own database: a project holds stories; every
edit (stories, thresholds, event edits, the mapping) is a new version (:mod:`.store`, its
tables in :mod:`.storage`); the events, plot graph, tree and mapping are derived stage by
stage (:mod:`.learning`); the exact solver shows what the agent will do (:mod:`.behaviour`);
Q-learning trains it in the background (:mod:`.training`) and publishing adds it to the
study's agents (:mod:`.publish`). :mod:`.service` is every action, for the pages
(:mod:`.routes`) and the command line (:mod:`.cli`).
"""
