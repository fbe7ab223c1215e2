"""Average-linkage agglomerative clustering of weighted points, cut at one distance, with an
optional story constraint between clusters.

Average linkage (UPGMA): the distance between two clusters is the mean distance over all pairs
of their sentences. When identical sentences are merged into one point first, a point stands
for ``weight`` sentences at distance 0 from each other, and giving it that weight makes the
result exactly that of clustering every sentence (the Lance-Williams update
``d(k, i+j) = (w_i d(k, i) + w_j d(k, j)) / (w_i + w_j)``). scipy and scikit-learn take no
weights, hence this module, compiled with numba.

The story constraint (Li et al.: two sentences of one story are rarely one event, so two
events are rarely told by the same stories): each cluster keeps the set of stories its
sentences come from (a bitset a cluster, the union when two merge), and clusters ``A`` and
``B`` are never merged while

    |stories(A) & stories(B)| / min(|stories(A)|, |stories(B)|) > max_shared_stories

and ``|stories(A) & stories(B)| >= min_shared_stories``. A penalty on pairs of sentences is
averaged away between two large clusters told by the same stories (going to the bank and
leaving it); this is not.

The algorithm is the generic one (Müllner 2011, "generic_linkage"): every cluster keeps its
nearest neighbour among the clusters it may merge with, the closest such pair is merged while
its distance is at most the cut, and only the rows whose neighbour was one of the two merged
clusters are rescanned. Only pairs within the cut are ever tested against the constraint.
Without it (``max_shared_stories >= 1``) the result is that of scipy's average linkage cut at
the same distance.
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp

__all__ = ["average_linkage_labels", "story_bitsets"]


@numba.njit(cache=True, inline="always")
def _popcount(x: np.uint64) -> int:
    x = x - ((x >> np.uint64(1)) & np.uint64(0x5555555555555555))
    x = (x & np.uint64(0x3333333333333333)) + ((x >> np.uint64(2)) & np.uint64(0x3333333333333333))
    x = (x + (x >> np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    return int((x * np.uint64(0x0101010101010101)) >> np.uint64(56))


@numba.njit(cache=True)
def _allowed(bits: np.ndarray, counts: np.ndarray, a: int, b: int, max_shared: float,
             min_shared: int) -> bool:
    if max_shared >= 1.0:
        return True
    shared = 0
    for w in range(bits.shape[1]):
        shared += _popcount(bits[a, w] & bits[b, w])
    if shared < min_shared:
        return True
    return shared <= max_shared * min(counts[a], counts[b])


@numba.njit(cache=True)
def _nearest(distance, active, bits, counts, k, threshold, max_shared, min_shared):
    """Nearest allowed active neighbour of ``k`` within ``threshold`` (-1, inf if none)."""
    best = np.inf
    best_j = -1
    for j in range(distance.shape[0]):
        if (active[j] and j != k and distance[k, j] <= threshold and distance[k, j] < best
                and _allowed(bits, counts, k, j, max_shared, min_shared)):
            best = distance[k, j]
            best_j = j
    return best_j, best


@numba.njit(cache=True)
def _generic(distance, weights, bits, threshold, max_shared, min_shared):
    """Merges (a into b) in order while an allowed pair is within ``threshold``; ``distance``
    and ``bits`` are overwritten."""
    n = distance.shape[0]
    active = np.ones(n, dtype=np.bool_)
    size = weights.astype(np.float64).copy()
    counts = np.zeros(n, dtype=np.int64)
    for i in range(n):
        for w in range(bits.shape[1]):
            counts[i] += _popcount(bits[i, w])
    nn = np.empty(n, dtype=np.int64)
    nn_distance = np.empty(n)
    for k in range(n):
        nn[k], nn_distance[k] = _nearest(distance, active, bits, counts, k, threshold,
                                         max_shared, min_shared)
    merges = np.empty((max(n - 1, 0), 2), dtype=np.int64)
    steps = 0
    while True:
        a = -1
        best = np.inf
        for k in range(n):
            if active[k] and nn_distance[k] < best:
                best = nn_distance[k]
                a = k
        if a < 0:
            break
        b = nn[a]
        merges[steps, 0] = a
        merges[steps, 1] = b
        steps += 1
        wa = size[a]
        wb = size[b]
        active[a] = False
        size[b] = wa + wb
        for w in range(bits.shape[1]):
            bits[b, w] |= bits[a, w]
        counts[b] = 0
        for w in range(bits.shape[1]):
            counts[b] += _popcount(bits[b, w])
        for k in range(n):
            if active[k] and k != b:
                d = (wa * distance[a, k] + wb * distance[b, k]) / (wa + wb)
                distance[b, k] = d
                distance[k, b] = d
        for k in range(n):
            if not active[k] or k == b:
                continue
            if nn[k] == a or nn[k] == b:
                nn[k], nn_distance[k] = _nearest(distance, active, bits, counts, k, threshold,
                                                 max_shared, min_shared)
            elif (distance[k, b] <= threshold and distance[k, b] < nn_distance[k]
                  and _allowed(bits, counts, k, b, max_shared, min_shared)):
                nn[k] = b
                nn_distance[k] = distance[k, b]
        nn[b], nn_distance[b] = _nearest(distance, active, bits, counts, b, threshold,
                                         max_shared, min_shared)
    return merges[:steps]


def story_bitsets(stories: sp.spmatrix) -> np.ndarray:
    """Point x story incidence (any non-zero) packed as rows of 64-bit words."""
    matrix = sp.csr_matrix(stories)
    n, m = matrix.shape
    bits = np.zeros((n, max((m + 63) // 64, 1)), dtype=np.uint64)
    rows = np.repeat(np.arange(n), np.diff(matrix.indptr))
    cols = matrix.indices[matrix.data != 0]
    rows = rows[matrix.data != 0]
    np.bitwise_or.at(bits, (rows, cols // 64),
                     np.left_shift(np.uint64(1), (cols % 64).astype(np.uint64)))
    return bits


def average_linkage_labels(distance: np.ndarray, threshold: float,
                           weights: np.ndarray | None = None,
                           stories: sp.spmatrix | None = None,
                           max_shared_stories: float = 1.0,
                           min_shared_stories: int = 1) -> np.ndarray:
    """Cluster label of each point: average linkage, merging while the distance between two
    clusters is at most ``threshold``. ``distance``: symmetric n x n (copied, not changed);
    ``weights``: how many sentences each point stands for (default 1 each); ``stories``: point
    x story incidence (sparse), needed for the story constraint (the module docstring) when
    ``max_shared_stories < 1``. Labels are 0, 1, ... in order of each cluster's first point."""
    n = distance.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    if not 0.0 <= max_shared_stories <= 1.0:
        raise ValueError(f"max_shared_stories must be in [0, 1], got {max_shared_stories}")
    if max_shared_stories < 1.0 and stories is None:
        raise ValueError("the story constraint (max_shared_stories < 1) needs stories")
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=np.float64)
    bits = (np.zeros((n, 1), dtype=np.uint64) if stories is None or max_shared_stories >= 1.0
            else story_bitsets(stories))
    if bits.shape[0] != n:
        raise ValueError(f"stories has {bits.shape[0]} rows, expected one a point ({n})")
    merges = _generic(np.array(distance, dtype=np.float64, copy=True), w, bits,
                      float(threshold), float(max_shared_stories), int(min_shared_stories))
    root = np.arange(n)
    for a, b in merges[::-1]:  # a joined b; b's own root is settled by the later merges
        root[a] = root[b]
    roots = root.tolist()
    first: dict[int, int] = {}
    return np.array([first.setdefault(r, len(first)) for r in roots], dtype=np.int64)
