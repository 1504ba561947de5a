"""Sobol indices of a metric from a polynomial chaos expansion fitted to its runs.

The runs' points are quantiles ``u`` in the unit cube (each parameter's value is its
distribution's quantile function of ``u``, so the parameters are independent and ``u``
is uniform). The metric is expanded in orthonormal Legendre polynomials of ``u`` (those
of ``chaospy.generate_expansion`` for the uniform distribution on [0, 1], the terms'
exponents from ``chaospy.glexindex``), the coefficients fitted by least squares. With an
orthonormal basis the variance is the sum of the squared coefficients of the non-constant
terms, so the Sobol indices follow from the coefficients alone
(Sudret 2008, Reliab. Eng. Syst. Saf. 93:964): the first-order index ``S1`` of a parameter
is the share of the terms in it alone, the total index ``ST`` the share of every term it
appears in. The Sobol indices of the metric as a function of ``u`` are those of the
metric as a function of the parameters, the quantile map being one-to-one per parameter.

Which expansion (sparse, Blatman & Sudret 2011, J. Comput. Phys. 230:2345, with the
orthogonal matching pursuit of Lüthen et al. 2021, SIAM/ASA JUQ 9:593): for each total
degree and hyperbolic truncation ``q`` in :data:`TRUNCATIONS` (``sum(alpha_i^q)^(1/q) <=
degree``), orthogonal matching pursuit adds, one at a time, the candidate term most
correlated with what the terms so far leave unexplained. How many terms to keep, and which
degree and ``q``, is chosen by :data:`FOLDS`-fold cross-validation in which the pursuit is
run again on each fold's training runs (an error the selection has not seen: the
leave-one-out error of the terms a pursuit chose on every run is optimistic). A metric
with kinks (Nkm, a maximum over load modes) then keeps the few tens of terms that the
runs support out of thousands of candidates, where a full expansion spends a coefficient,
and its sampling noise, on each. The degree grows while the cross-validated error falls
(two degrees without a better one end a truncation). ``Q²`` = 1 - that error over the
variance says how much of the metric the surrogate explains; the rest is not in its
indices.

Intervals: the runs are resampled with replacement :data:`RESAMPLES` times, the chosen
terms refitted to each resample by least squares and their indices taken; ``*_conf`` is the
half-width of the central 95 % of those (as SALib's ``*_conf`` is a half-width). They hold
the sampling error of the coefficients, not the choice of the terms nor the truncation
error (which ``Q²`` measures).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

OVERSAMPLING = 2.0
"""Fewest runs per kept term (and per term of the first design's degree-2 expansion)."""
MAX_DEGREE = 20
"""Highest total degree tried."""
MAX_CANDIDATES = 3000
"""Most candidate terms of one degree and truncation (more are not tried)."""
TRUNCATIONS = (0.75, 1.0)
"""Hyperbolic truncation exponents ``q`` tried."""
FOLDS = 5
"""Folds of the cross-validation that chooses the terms."""
PATIENCE = 2
"""Degrees without a smaller cross-validated error after which a truncation stops."""
RESAMPLES = 300
"""Bootstrap resamples of the intervals."""
CONFIDENCE = 0.95
CONSTANT = 1e-9
"""Relative spread [-] under which a metric is taken as constant: every index 0 (a fit
would share out round-off)."""


@dataclass(frozen=True)
class ChaosIndices:
    """The Sobol indices of one metric from its expansion.

    Attributes:
        S1: first-order index of each parameter [-].
        S1_conf: half-width of its bootstrap 95 % interval [-].
        ST: total index of each parameter [-].
        ST_conf: half-width of its bootstrap 95 % interval [-].
        degree: total degree of the candidate terms the chosen ones were taken from.
        truncation: their hyperbolic truncation exponent ``q``.
        terms: number of chosen terms (with the constant).
        q2: cross-validated ``Q²`` [-] (1: the expansion predicts every left-out run).
        runs: runs fitted.
    """

    S1: np.ndarray
    S1_conf: np.ndarray
    ST: np.ndarray
    ST_conf: np.ndarray
    degree: int
    truncation: float
    terms: int
    q2: float
    runs: int

    @property
    def widest(self) -> int:
        """Index of the parameter with the widest total-index interval."""
        return int(np.argmax(self.ST_conf))


@functools.lru_cache(maxsize=64)
def multi_indices(dimensions: int, degree: int, truncation: float) -> np.ndarray:
    """The exponents (terms x dimensions) of an expansion, the constant first (chaospy)."""
    import chaospy

    return chaospy.glexindex(
        start=0, stop=degree + 1, dimensions=dimensions, cross_truncation=truncation
    )


def term_count(dimensions: int, degree: int, truncation: float) -> int:
    """Number of terms of an expansion of ``degree`` in ``dimensions`` (with the constant)."""
    return len(multi_indices(dimensions, degree, truncation))


def smallest_runs(dimensions: int) -> int:
    """Runs a degree-2 (full) expansion needs: :data:`OVERSAMPLING` runs per term."""
    return int(np.ceil(OVERSAMPLING * term_count(dimensions, 2, 1.0)))


def legendre(unit: np.ndarray, degree: int) -> np.ndarray:
    """Orthonormal Legendre polynomials on [0, 1] at ``unit``: (..., degree + 1).

    ``sqrt(2k + 1) P_k(2u - 1)`` (Bonnet's recurrence), of unit variance under the uniform
    distribution on [0, 1], as chaospy's ``generate_expansion(normed=True)`` gives them.
    """
    x = 2.0 * np.asarray(unit, dtype=float) - 1.0
    p = np.empty(x.shape + (degree + 1,))
    p[..., 0] = 1.0
    if degree >= 1:
        p[..., 1] = x
    for k in range(1, degree):
        p[..., k + 1] = ((2 * k + 1) * x * p[..., k] - k * p[..., k - 1]) / (k + 1)
    return p * np.sqrt(2.0 * np.arange(degree + 1) + 1.0)


def basis(unit: np.ndarray, exponents: np.ndarray) -> np.ndarray:
    """The terms (products of orthonormal Legendre polynomials) at ``unit``: runs x terms."""
    table = legendre(unit, int(exponents.max(initial=0)))
    psi = np.ones((unit.shape[0], len(exponents)))
    for j in range(unit.shape[1]):
        psi *= table[:, j, exponents[:, j]]
    return psi


def _indices(coef: np.ndarray, involves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First-order and total indices from orthonormal-basis coefficients (constant first)."""
    power = coef**2 * involves.any(axis=1)
    variance = power.sum()
    if variance <= 0.0:
        zero = np.zeros(involves.shape[1])
        return zero, zero
    alone = involves.sum(axis=1) == 1
    s1 = (power[:, None] * (involves & alone[:, None])).sum(axis=0) / variance
    st = (power[:, None] * involves).sum(axis=0) / variance
    return s1, st


def pursuit(
    psi: np.ndarray, y: np.ndarray, most: int, held_out: np.ndarray | None = None
) -> tuple[list[int], list[np.ndarray]]:
    """Orthogonal matching pursuit of ``y`` on the columns of ``psi`` (column 0 first).

    Each step adds the column most correlated (after normalising) with the residual and
    refits every chosen column by least squares (a Gram-Schmidt column of the chosen
    ones). Stops at ``most`` columns or when no column is left independent of the chosen.

    Args:
        psi: (runs, candidates) the candidate terms at the runs.
        y: (runs,) the metric.
        most: most columns to choose.
        held_out: (other runs, candidates) the terms at runs left out of the fit, or None.

    Returns:
        The chosen columns in order and, with ``held_out``, the predictions at those runs
        of the fit on the first 1, 2, ... chosen columns.
    """
    norms = np.linalg.norm(psi, axis=0)
    q = np.zeros((len(y), most))
    q_out = None if held_out is None else np.zeros((len(held_out), most))
    free = np.ones(psi.shape[1], dtype=bool)
    residual = np.array(y, dtype=float)
    chosen: list[int] = []
    predictions: list[np.ndarray] = []
    while len(chosen) < most and free.any():
        k = len(chosen)
        if k == 0:
            j = 0
        else:
            score = np.abs(psi.T @ residual) / np.maximum(norms, 1e-300)
            j = int(np.argmax(np.where(free, score, -1.0)))
        free[j] = False
        proj = q[:, :k].T @ psi[:, j]
        v = psi[:, j] - q[:, :k] @ proj
        again = q[:, :k].T @ v  # a second Gram-Schmidt pass for round-off
        v -= q[:, :k] @ again
        length = float(np.linalg.norm(v))
        if length < 1e-8 * norms[j]:
            continue
        q[:, k] = v / length
        weight = float(q[:, k] @ y)
        residual -= weight * q[:, k]
        if q_out is not None:
            q_out[:, k] = (held_out[:, j] - q_out[:, :k] @ (proj + again)) / length
            previous = predictions[-1] if predictions else np.zeros(len(held_out))
            predictions.append(previous + weight * q_out[:, k])
        chosen.append(j)
    return chosen, predictions


def cross_validated_errors(psi: np.ndarray, y: np.ndarray, seed: int = 0) -> np.ndarray:
    """Mean squared error [y²] on left-out runs of the pursuit's first 1, 2, ... terms.

    :data:`FOLDS` folds (runs assigned at random, ``seed``); on each, the pursuit is run
    on the other folds' runs (at most :data:`OVERSAMPLING` runs per term) and predicts the
    fold's.
    """
    n = len(y)
    fold = np.random.default_rng(seed).permutation(n) % FOLDS
    most = min(psi.shape[1], int(np.sum(fold != 0) / OVERSAMPLING))
    squared = np.zeros(most)
    reached = most
    for f in range(FOLDS):
        train = fold != f
        _, predictions = pursuit(psi[train], y[train], most, psi[~train])
        reached = min(reached, len(predictions))
        for k, prediction in enumerate(predictions[:reached]):
            squared[k] += np.sum((y[~train] - prediction) ** 2)
    return squared[:reached] / n


def _weighted_fit(psi: np.ndarray, y: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Least-squares coefficients with each run counted ``weight`` times (a resample).

    Solves the normal equations (the basis is orthonormal and the runs at least
    :data:`OVERSAMPLING` per term, so they are well conditioned); falls back to
    ``lstsq`` if they are singular.
    """
    gram = psi.T @ (psi * weight[:, None])
    try:
        return np.linalg.solve(gram, psi.T @ (weight * y))
    except np.linalg.LinAlgError:
        rows = np.repeat(np.arange(len(y)), weight.astype(int))
        return np.linalg.lstsq(psi[rows], y[rows], rcond=None)[0]


def _choose(unit: np.ndarray, y: np.ndarray) -> tuple[int, float, np.ndarray, np.ndarray, float]:
    """The sparse expansion of least cross-validated error: degree, q, terms, involves, error."""
    n, d = unit.shape
    if n < smallest_runs(d):
        raise ValueError(
            f"{n} runs support no expansion in {d} parameters; allowed: at "
            f"least {smallest_runs(d)} runs"
        )
    best = None
    for q in TRUNCATIONS:
        least, stale = np.inf, 0
        for degree in range(1, MAX_DEGREE + 1):
            size = term_count(d, degree, q)
            if stale >= PATIENCE or size > MAX_CANDIDATES:
                break
            if q < 1.0 and size == term_count(d, degree, 1.0):
                continue
            exponents = multi_indices(d, degree, q)
            psi = basis(unit, exponents)
            errors = cross_validated_errors(psi, y)
            k = int(np.argmin(errors))
            stale = 0 if errors[k] < least else stale + 1
            least = min(least, errors[k])
            if best is None or errors[k] < best[4]:
                best = (degree, q, psi, exponents, errors[k], k + 1)
    degree, q, psi, exponents, error, terms = best
    chosen, _ = pursuit(psi, y, terms)
    return degree, q, psi[:, chosen], exponents[chosen] > 0, error


def chaos_indices(
    unit: np.ndarray, y: np.ndarray, seed: int = 1, resamples: int = RESAMPLES
) -> ChaosIndices:
    """Fit an expansion to the runs ``(unit, y)`` and return its Sobol indices.

    Args:
        unit: (runs, parameters) quantiles in [0, 1], independent and uniform.
        y: (runs,) the metric at each run (finite).
        seed: seed of the bootstrap resampling.
        resamples: bootstrap resamples.

    A metric constant to :data:`CONSTANT` gets indices 0 (degree 0, one term).

    Raises:
        ValueError: fewer runs than :func:`smallest_runs`.
    """
    unit, y = np.asarray(unit, dtype=float), np.asarray(y, dtype=float)
    if np.ptp(y) <= CONSTANT * np.max(np.abs(y)):
        zero = np.zeros(unit.shape[1])
        return ChaosIndices(zero, zero, zero, zero, 0, 1.0, 1, 1.0, len(y))
    degree, q, psi, involves, error = _choose(unit, y)
    coef = np.linalg.lstsq(psi, y, rcond=None)[0]
    s1, st = _indices(coef, involves)
    rng = np.random.default_rng(seed)
    n = len(y)
    draws = np.empty((resamples, 2, unit.shape[1]))
    for k in range(resamples):
        weight = np.bincount(rng.integers(0, n, n), minlength=n).astype(float)
        draws[k] = _indices(_weighted_fit(psi, y, weight), involves)
    tail = 100.0 * (1.0 - CONFIDENCE) / 2.0
    low, high = np.percentile(draws, [tail, 100.0 - tail], axis=0)
    half = (high - low) / 2.0
    variance = float(np.var(y))
    q2 = 1.0 - error / variance if variance > 0.0 else 1.0
    return ChaosIndices(s1, half[0], st, half[1], degree, q, psi.shape[1], q2, n)
