"""Sobol indices of a cheap surrogate by randomised quasi-Monte Carlo (Saltelli/Jansen).

Where an expansion holds a transform of a metric (``1/Nkm``, ``log Nkm``), the metric's
indices are not sums of its coefficients: they are taken from the surrogate
``f(u) = g^-1(expansion(u))`` evaluated on a large, fixed quasi-random sample. The
sample is Saltelli's: two point sets ``A``, ``B`` of a scrambled Sobol' sequence in twice
the dimensions (``scipy.stats.qmc.Sobol``) and, for each parameter ``j``, ``AB_j`` = ``A``
with column ``j`` from ``B``. The estimators are those of SALib's ``sobol.analyze``
(Saltelli et al. 2010, Comput. Phys. Commun. 181:259): first order
``S1_j = mean(f(B) (f(AB_j) - f(A))) / V`` and Jansen's total
``ST_j = mean((f(A) - f(AB_j))^2) / (2 V)``, ``V`` the variance of ``f`` over ``A`` and
``B`` together.

Their own error: the sample is :data:`REPLICATES` independent scramblings of
:data:`BASE_POINTS` points each; the estimate is the mean of the replicates' and its
standard error the replicates' standard deviation over ``sqrt(REPLICATES)`` (randomised
QMC, Owen 1997). The point set of the first replicate is reused, unchanged, for every
coefficient set of a bootstrap (the spread of a bootstrap then holds the coefficients'
sampling error alone).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

BASE_POINTS = 8192
"""Points in ``A`` (and ``B``) of one replicate; a power of two (a Sobol' net)."""
REPLICATES = 8
"""Independent scramblings whose spread gives the estimate's own error."""
CHUNK = 32
"""Coefficient sets evaluated at once (bounds the memory: runs x CHUNK values per set)."""


@functools.lru_cache(maxsize=4)
def saltelli_points(dimensions: int, replicate: int, seed: int = 0) -> np.ndarray:
    """Saltelli's sample of one replicate: ``(d + 2, BASE_POINTS, d)``, rows A, B, AB_1..d.

    Read-only (cached). ``replicate`` selects an independent scrambling of the same
    ``seed``.
    """
    from scipy.stats import qmc

    rng = np.random.default_rng([seed, replicate])
    both = qmc.Sobol(2 * dimensions, scramble=True, seed=rng).random(BASE_POINTS)
    a, b = both[:, :dimensions], both[:, dimensions:]
    mixed = np.repeat(a[None], dimensions, axis=0)
    for j in range(dimensions):
        mixed[j, :, j] = b[:, j]
    points = np.concatenate([a[None], b[None], mixed])
    points.setflags(write=False)
    return points


def saltelli_indices(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """S1 and ST from the values at Saltelli's points.

    Args:
        values: ``(d + 2, N, ...)``: the function at A, B, AB_1..d (trailing axes: e.g.
            one per coefficient set).

    Returns:
        ``S1``, ``ST``: ``(d, ...)`` [-]; zero where the variance is zero.
    """
    f_a, f_b, f_ab = values[0], values[1], values[2:]
    variance = np.var(np.concatenate([f_a, f_b]), axis=0)
    scale = np.where(variance > 0.0, variance, np.inf)
    s1 = np.mean(f_b * (f_ab - f_a), axis=1) / scale
    st = 0.5 * np.mean((f_a - f_ab) ** 2, axis=1) / scale
    return s1, st


def surrogate_indices(
    surrogate: Callable[[np.ndarray], np.ndarray], dimensions: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Indices of ``surrogate`` over :data:`REPLICATES` replicates and their own error.

    Args:
        surrogate: maps points ``(..., d)`` in the unit cube to values ``(...)``.
        dimensions: ``d``.

    Returns:
        ``S1``, ``ST`` (the replicates' mean) and the standard errors of each [-].
    """
    s1, st = zip(
        *(saltelli_indices(surrogate(saltelli_points(dimensions, r))) for r in range(REPLICATES)),
        strict=True,
    )
    s1, st = np.array(s1), np.array(st)
    spread = np.sqrt(REPLICATES)
    return (
        s1.mean(axis=0),
        st.mean(axis=0),
        s1.std(axis=0, ddof=1) / spread,
        st.std(axis=0, ddof=1) / spread,
    )


def resampled_indices(
    terms: Callable[[np.ndarray], np.ndarray],
    backward: Callable[[np.ndarray], np.ndarray],
    coefficients: np.ndarray,
    dimensions: int,
) -> np.ndarray:
    """Indices of ``backward(terms(u) @ c)`` for each coefficient set ``c``, one sample.

    Args:
        terms: maps points ``(m, d)`` to the chosen terms there ``(m, terms)``.
        backward: the output transform's inverse (the metric from the expansion's value).
        coefficients: ``(terms, sets)``.
        dimensions: ``d``.

    Returns:
        ``(sets, 2, d)``: S1 and ST of each set on the first replicate's points [-]
        (NaN for a set whose surrogate is not finite at every point).
    """
    points = saltelli_points(dimensions, 0)
    psi = terms(points.reshape(-1, dimensions))
    out = np.empty((coefficients.shape[1], 2, dimensions))
    for start in range(0, coefficients.shape[1], CHUNK):
        block = coefficients[:, start : start + CHUNK]
        values = backward(psi @ block).reshape(points.shape[:2] + (block.shape[1],))
        s1, st = saltelli_indices(values)
        bad = ~np.isfinite(values).all(axis=(0, 1))
        s1[:, bad] = st[:, bad] = np.nan
        out[start : start + block.shape[1]] = np.stack([s1.T, st.T], axis=1)
    return out
