"""The clustering's configurations by name, as ``quixote stories learn --clustering`` and the
workbench's clustering setting name them.

``one-cut`` (the default) cuts average linkage once, at the shipped constants; ``consensus``
clusters by the events that the settings of
:data:`~agents.story_learning.clustering.CONSENSUS` agree on: the best configuration on the
crowd corpora, a few seconds slower. The names live here, apart from the clustering, so that
a command line or a form can offer them without loading the clustering's libraries.
"""

from __future__ import annotations

from agents.story_learning.clustering_config import ClusteringConfig, consensus

__all__ = ["CLUSTERINGS", "DEFAULT_CLUSTERING", "DESCRIPTIONS", "named_clustering"]

CLUSTERINGS = ("one-cut", "consensus")
"""The configurations' names."""
DESCRIPTIONS = {"one-cut": "one cut (default)",
                "consensus": "consensus of 144 settings (slower)"}
"""Each name as a form offers it."""
DEFAULT_CLUSTERING = "one-cut"
"""The name of the shipped default."""


def named_clustering(name: str, config: ClusteringConfig | None = None) -> ClusteringConfig:
    """``config`` (default: the shipped constants) as the configuration ``name`` clusters.

    >>> named_clustering("consensus").consensus_cut
    0.65
    >>> named_clustering("one-cut").consensus
    ()
    """
    if name not in CLUSTERINGS:
        raise ValueError(f"clustering {name!r} is not known; expected one of {CLUSTERINGS!r}")
    config = config or ClusteringConfig()
    return consensus(config) if name == "consensus" else config
