"""Average-linkage agglomerative clustering of weighted points, cut at one distance.

Average linkage (UPGMA): the distance between two clusters is the mean distance over all pairs
of their sentences. When identical sentences are merged into one point first, a point stands
for ``weight`` sentences at distance 0 from each other, and giving it that weight makes the
result exactly that of clustering every sentence (the Lance-Williams update
``d(k, i+j) = (w_i d(k, i) + w_j d(k, j)) / (w_i + w_j)``). scipy and scikit-learn take no
weights, hence this module: the nearest-neighbour-chain algorithm (Murtagh 1983), O(n^2)
time and one n x n matrix, compiled with numba.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["average_linkage_labels"]


@numba.njit(cache=True)
def _nn_chain(distance: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Merges as rows (a, b, height); ``distance`` is overwritten."""
    n = distance.shape[0]
    active = np.ones(n, dtype=np.bool_)
    size = weights.astype(np.float64).copy()
    chain = np.empty(n, dtype=np.int64)
    merges = np.empty((max(n - 1, 0), 3), dtype=np.float64)
    length = 0
    for step in range(n - 1):
        if length == 0:
            for i in range(n):
                if active[i]:
                    chain[0] = i
                    length = 1
                    break
        while True:
            a = chain[length - 1]
            if length > 1:
                b = chain[length - 2]
                best = distance[a, b]
            else:
                b = -1
                best = np.inf
            for k in range(n):
                if active[k] and k != a and distance[a, k] < best:
                    best = distance[a, k]
                    b = k
            if length > 1 and b == chain[length - 2]:
                break
            chain[length] = b
            length += 1
        length -= 2
        merges[step, 0] = a
        merges[step, 1] = b
        merges[step, 2] = best
        wa = size[a]
        wb = size[b]
        for k in range(n):
            if active[k] and k != a and k != b:
                d = (wa * distance[a, k] + wb * distance[b, k]) / (wa + wb)
                distance[b, k] = d
                distance[k, b] = d
        active[a] = False
        size[b] = wa + wb
    return merges


def average_linkage_labels(distance: np.ndarray, threshold: float,
                           weights: np.ndarray | None = None) -> np.ndarray:
    """Cluster label of each point: average linkage, merging while the distance between two
    clusters is at most ``threshold``. ``distance``: symmetric n x n (copied, not changed);
    ``weights``: how many sentences each point stands for (default 1 each). Labels are
    0, 1, ... in order of each cluster's first point."""
    n = distance.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=np.float64)
    merges = _nn_chain(np.array(distance, dtype=np.float64, copy=True), w)
    parent = np.arange(n)

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    # Average linkage has no inversions, so the clusters at the cut are the components of
    # the merges at or below it, whatever order the chain found them in.
    for a, b, height in merges:
        if height <= threshold:
            parent[root(int(a))] = root(int(b))
    roots = [root(i) for i in range(n)]
    first: dict[int, int] = {}
    return np.array([first.setdefault(r, len(first)) for r in roots], dtype=np.int64)
