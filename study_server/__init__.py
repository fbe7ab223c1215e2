"""Study server: a Flask application that runs the paper's user study with real participants
(blind, randomized pairwise comparisons of replays), stores every answer, and gives the
researcher a live view and exports.

Third stage of the pipeline: replays -> study -> answers.
"""
