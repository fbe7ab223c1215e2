"""Numbers that come out the same on every machine.

Matrix products (numpy's OpenBLAS, torch's kernels) are computed by code chosen for the
processor at run time: an AVX-512 machine, an AVX2 one and a generic build add the same
products in different orders, so a cosine can differ in its last bits (``0.9999999999999956``
here, ``1.0000000000000022`` there). Those bits reach the reward through a match's weight,
and plain Q-learning, whose exact ties and near ties are chaotic, can then learn another
agent from the same stories and seed. Every similarity and distance that such a kernel
computes is therefore rounded to :data:`DECIMALS` places before anything is decided from
it: far finer than any threshold or report (three places), far coarser than the float64
kernels' differences (about 1e-15).

The sentence encoder computes in float32, where the kernels differ far more: torch's AVX2
kernels and its generic ones (``ATEN_CPU_CAPABILITY=default``) gave cosines of the shipped
free text's sentences up to 4.1e-7 apart (median 5.5e-8). Rounding cannot make such a value
the same everywhere (one on a rounding boundary goes either way), so a figure that only
reports the encoder's cosines (a grounded event's similarity in the mapping file) is written
to :data:`ENCODER_DECIMALS` places, where a difference of 4.1e-7 moves the last digit for at
most about one value in 1,200; a decision from them differs only between candidates that close.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DECIMALS", "ENCODER_DECIMALS", "stable"]

DECIMALS = 6
"""Decimal places kept of a similarity or distance computed by a processor-dependent kernel."""
ENCODER_DECIMALS = 3
"""Decimal places written of a figure that reports the float32 sentence encoder's cosines."""


def stable(values: np.ndarray) -> np.ndarray:
    """``values`` rounded to :data:`DECIMALS` places (a new array; float64)."""
    return np.round(np.asarray(values, dtype=np.float64), DECIMALS)
