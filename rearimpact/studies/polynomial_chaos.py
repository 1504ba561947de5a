"""Sobol indices of a metric from a polynomial chaos expansion fitted to its runs.

The runs' points are quantiles ``u`` in the unit cube (each parameter's value is its
distribution's quantile function of ``u``, so the parameters are independent and ``u``
is uniform). The metric is expanded in orthonormal Legendre polynomials of ``u`` (those
of ``chaospy.generate_expansion`` for the uniform distribution on [0, 1], the terms'
exponents in ``chaospy.glexindex``'s order), the coefficients fitted by least squares. With an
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
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np
from threadpoolctl import threadpool_limits

from rearimpact.studies.surrogate_monte_carlo import (
    resampled_indices,
    saltelli_points,
    surrogate_indices,
)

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
EARLY_STOP = 0.5
EARLY_STOP_STEPS = 20
"""The cross-validation's pursuits stop once every transform's least error is this share
of the steps old (and at least this many steps)."""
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
        q2: cross-validated ``Q²`` [-] of the metric itself (1: the expansion predicts
            every left-out run).
        runs: runs fitted.
        transform: the output transform whose expansion it is (``identity``, ``log``,
            ``inverse``).
        mc_error: largest standard error [-] of a total index from the quasi-Monte Carlo
            of a transformed surrogate (0: indices from the coefficients).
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
    transform: str = "identity"
    mc_error: float = 0.0

    @property
    def widest(self) -> int:
        """Index of the parameter with the widest total-index interval."""
        return int(np.argmax(self.ST_conf))


@functools.lru_cache(maxsize=64)
def multi_indices(dimensions: int, degree: int, truncation: float) -> np.ndarray:
    """The exponents (terms x dimensions) of an expansion, the constant first.

    Every ``alpha`` with ``(sum (alpha_i / degree)^q)^(1/q) <= 1`` (to ``1e-12 d``), in
    ``chaospy.glexindex``'s order (lexicographic, the last dimension first), as
    ``glexindex(0, degree + 1, dimensions, cross_truncation=q)`` gives them, without
    chaospy's import. Read-only (cached).
    """
    scale = max(degree, 1)
    nudge = 1.0 + 1e-12 * dimensions
    steps = (np.arange(degree + 1) / scale) ** truncation
    exponents = np.zeros((1, 0), dtype=int)
    partial = np.zeros(1)
    for _ in range(dimensions):
        grown = partial[:, None] + steps
        row, col = np.nonzero(grown <= nudge**truncation * (1.0 + 1e-9))  # a loose prune
        exponents = np.column_stack([exponents[row], col])
        partial = grown[row, col]
    norm = np.sum((exponents / scale) ** truncation, axis=-1) ** (1.0 / truncation)
    exponents = exponents[norm <= nudge]
    exponents = exponents[np.lexsort(exponents.T)]
    exponents.setflags(write=False)
    return exponents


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
    """The terms (products of orthonormal Legendre polynomials) at ``unit``: runs x terms.

    A factor of exponent 0 is 1 and is not multiplied in (a term of a sparse expansion
    involves a few of the parameters).
    """
    table = legendre(unit, int(exponents.max(initial=0)))
    psi = np.ones((unit.shape[0], len(exponents)))
    for j in range(unit.shape[1]):
        (acting,) = np.nonzero(exponents[:, j])
        if len(acting):
            psi[:, acting] *= table[:, j, exponents[acting, j]]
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


@dataclass(frozen=True)
class OutputTransform:
    """A map ``g`` of the metric whose expansion is fitted (the surrogate is ``g^-1``).

    Attributes:
        name: as printed (``identity``, ``log``, ``inverse``).
        forward: ``g``, metric -> the fitted output.
        backward: ``g^-1``, the expansion's value -> the metric (NaN where it has none).
        positive: ``g`` admits only metrics > 0 at every run.
    """

    name: str
    forward: Callable[[np.ndarray], np.ndarray]
    backward: Callable[[np.ndarray], np.ndarray]
    positive: bool

    def admits(self, y: np.ndarray) -> bool:
        """Whether every run's metric is in the transform's domain."""
        return not self.positive or bool(np.all(y > 0.0))


def _reciprocal(value: np.ndarray) -> np.ndarray:
    """``1/value`` of a positive metric's inverse; NaN where the expansion is not > 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(value > 0.0, 1.0 / value, np.nan)


def _exponential(value: np.ndarray) -> np.ndarray:
    with np.errstate(over="ignore"):
        return np.exp(value)


IDENTITY = OutputTransform("identity", np.asarray, np.asarray, positive=False)
TRANSFORMS = (
    IDENTITY,
    OutputTransform("log", np.log, _exponential, positive=True),
    OutputTransform("inverse", np.reciprocal, _reciprocal, positive=True),
)
"""Output transforms tried; the one of least cross-validated error in the metric's units
is kept (:data:`MARGIN`). Indices are analytic for the identity only."""
MARGIN = 0.02
"""A transform is kept over the identity only if its cross-validated error is smaller by
more than this share (its indices then carry a Monte Carlo error and cost a sampling)."""


def pursuit(
    psi: np.ndarray, targets: np.ndarray, train: np.ndarray, most: int
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Orthogonal matching pursuits, one per column of ``targets``, in lockstep.

    Each step adds, for each pursuit, the column of ``psi`` most correlated (after
    normalising on its training runs) with its residual, and refits every column it chose
    by least squares on its training runs (a Gram-Schmidt column of the chosen ones, two
    passes for round-off). Column 0 is chosen first. A pursuit whose best column is
    dependent on those it chose (to 1e-8) discards it and takes the next. The pursuits
    share the correlation product ``psi.T @ residuals`` (one pass over ``psi`` a step for
    every fold and output transform).

    Args:
        psi: (runs, candidates) the candidate terms at every run.
        targets: (runs, pursuits) the output each pursuit fits.
        train: (runs, pursuits) the runs each pursuit fits (the others it predicts).
        most: most columns to choose.

    Yields:
        After each step, the columns chosen at this step (pursuits,) and the fitted value
        (pursuits, runs) of each pursuit's least-squares fit on all its columns so far, at
        every run (at a left-out run, its prediction). Stops at ``most`` columns or once a
        pursuit has no column left independent of those it chose.
    """
    runs, candidates = psi.shape
    count = targets.shape[1]
    weight = train.astype(float)
    norms = np.maximum(np.sqrt((psi**2).T @ weight), 1e-300)
    q = np.zeros((count, runs, most))
    free = np.ones((candidates, count), dtype=bool)
    residual = targets * weight
    fitted = np.zeros((count, runs))
    for k in range(most):
        if k == 0:
            picks = np.zeros(count, dtype=int)
        else:
            score = np.where(free, np.abs(psi.T @ residual), -1.0) / norms
            picks = np.argmax(score, axis=0)
        for b in range(count):
            basis_b, mask = q[b, :, :k], weight[:, b]
            while True:
                j = picks[b]
                free[j, b] = False
                v = psi[:, j] - basis_b @ (basis_b.T @ (psi[:, j] * mask))
                v -= basis_b @ (basis_b.T @ (v * mask))
                length = float(np.linalg.norm(v * mask))
                if length >= 1e-8 * norms[j, b]:
                    break
                if not free[:, b].any():
                    return
                score = np.where(free[:, b], np.abs(psi.T @ residual[:, b]), -1.0)
                picks[b] = int(np.argmax(score / norms[:, b]))
            q[b, :, k] = v / length
            coefficient = float(q[b, :, k] @ (targets[:, b] * mask))
            residual[:, b] -= coefficient * q[b, :, k] * mask
            fitted[b] += coefficient * q[b, :, k]
        yield picks.copy(), fitted


def cross_validated_errors(
    psi: np.ndarray, y: np.ndarray, transforms: Sequence[OutputTransform], seed: int = 0
) -> np.ndarray:
    """Mean squared error [y²] on left-out runs of the pursuit's first 1, 2, ... terms.

    :data:`FOLDS` folds (runs assigned at random, ``seed``); on each, the pursuit of each
    transformed output is run on the other folds' runs (at most :data:`OVERSAMPLING` runs
    per term) and predicts the fold's, transformed back to the metric's units (a
    prediction outside the transform's range: an infinite error). The pursuits stop early
    once every transform's least error is :data:`EARLY_STOP` of the steps old (and at
    least :data:`EARLY_STOP_STEPS` steps).

    Returns:
        (transforms, steps) the errors.
    """
    n = len(y)
    fold = np.random.default_rng(seed).permutation(n) % FOLDS
    most = min(psi.shape[1], int(np.sum(fold != 0) / OVERSAMPLING))
    held = np.tile(fold[:, None] == np.arange(FOLDS), (1, len(transforms)))
    targets = np.repeat(np.column_stack([t.forward(y) for t in transforms]), FOLDS, axis=1)
    errors: list[np.ndarray] = []
    best, best_step = np.full(len(transforms), np.inf), np.zeros(len(transforms))
    for k, (_, fitted) in enumerate(pursuit(psi, targets, ~held, most)):
        squared = np.zeros(len(transforms))
        for i, transform in enumerate(transforms):
            block = slice(i * FOLDS, (i + 1) * FOLDS)
            predicted = transform.backward(fitted[block].T[held[:, block]])  # run by run
            squared[i] = np.sum((y - predicted) ** 2)
        errors.append(np.where(np.isfinite(squared), squared, np.inf) / n)
        better = errors[-1] < best
        best[better], best_step[better] = errors[-1][better], k
        if np.all(k - best_step >= max(EARLY_STOP_STEPS, EARLY_STOP * k)):
            break
    return np.array(errors).T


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


@dataclass(frozen=True)
class _Choice:
    """A candidate expansion: its truncation, transform, number of terms and CV error."""

    degree: int
    truncation: float
    transform: OutputTransform
    terms: int
    error: float


def _choose(
    unit: np.ndarray, y: np.ndarray, transforms: Sequence[OutputTransform]
) -> list[_Choice]:
    """Per transform, the sparse expansion of least cross-validated error; best first."""
    n, d = unit.shape
    if n < smallest_runs(d):
        raise ValueError(
            f"{n} runs support no expansion in {d} parameters; allowed: at "
            f"least {smallest_runs(d)} runs"
        )
    transforms = [t for t in transforms if t.admits(y)]
    best: dict[str, _Choice] = {}
    for q in TRUNCATIONS:
        least, stale = np.inf, 0
        for degree in range(1, MAX_DEGREE + 1):
            size = term_count(d, degree, q)
            if stale >= PATIENCE or size > MAX_CANDIDATES:
                break
            if q < 1.0 and size == term_count(d, degree, 1.0):
                continue
            errors = cross_validated_errors(basis(unit, multi_indices(d, degree, q)), y, transforms)
            lowest = float(errors.min())
            stale = 0 if lowest < least else stale + 1
            least = min(least, lowest)
            for transform, path in zip(transforms, errors, strict=True):
                k = int(np.argmin(path))
                if transform.name not in best or path[k] < best[transform.name].error:
                    best[transform.name] = _Choice(degree, q, transform, k + 1, float(path[k]))
    return sorted(
        best.values(), key=lambda c: c.error * (1.0 if c.transform is IDENTITY else 1.0 + MARGIN)
    )


def _fit(unit: np.ndarray, y: np.ndarray, choice: _Choice) -> tuple[np.ndarray, np.ndarray]:
    """The pursuit of ``choice`` on every run: its terms' exponents and the transformed output."""
    d = unit.shape[1]
    exponents = multi_indices(d, choice.degree, choice.truncation)
    target = choice.transform.forward(y)[:, None]
    steps = pursuit(basis(unit, exponents), target, np.ones_like(target, dtype=bool), choice.terms)
    return exponents[[int(picks[0]) for picks, _ in steps]], target[:, 0]


def _half_widths(draws: np.ndarray) -> np.ndarray:
    """Half-widths of the central :data:`CONFIDENCE` of ``draws`` (resamples first)."""
    tail = 100.0 * (1.0 - CONFIDENCE) / 2.0
    low, high = np.nanpercentile(draws, [tail, 100.0 - tail], axis=0)
    return (high - low) / 2.0


@threadpool_limits.wrap(limits=1, user_api="blas")
def chaos_indices(
    unit: np.ndarray,
    y: np.ndarray,
    seed: int = 1,
    resamples: int = RESAMPLES,
    transforms: Sequence[OutputTransform] = TRANSFORMS,
) -> ChaosIndices:
    """Fit an expansion to the runs ``(unit, y)`` and return its Sobol indices.

    Args:
        unit: (runs, parameters) quantiles in [0, 1], independent and uniform.
        y: (runs,) the metric at each run (finite).
        seed: seed of the bootstrap resampling.
        resamples: bootstrap resamples.
        transforms: the output transforms to choose from (:data:`TRANSFORMS`).

    The expansion of the identity gives its indices from its coefficients; that of another
    transform ``g`` from the surrogate ``g^-1(expansion)`` by quasi-Monte Carlo
    (:mod:`rearimpact.studies.surrogate_monte_carlo`; each bootstrap resample refitted and
    evaluated on the same points), its standard error ``e`` added to the bootstrap's
    half-width ``h`` as ``sqrt(h^2 + (z e)^2)`` (``z`` = 1.96 at 95 %). A transform whose
    surrogate is not finite everywhere in the cube (``1/x`` of an expansion that reaches 0)
    is passed over for the next best. A metric constant to :data:`CONSTANT` gets indices 0
    (degree 0, one term). BLAS runs on one thread here: the products are small, and
    OpenBLAS' threads on a loaded machine spent many times their work's CPU time waiting.

    Raises:
        ValueError: fewer runs than :func:`smallest_runs`.
    """
    unit, y = np.asarray(unit, dtype=float), np.asarray(y, dtype=float)
    n, d = unit.shape
    if np.ptp(y) <= CONSTANT * np.max(np.abs(y)):
        zero = np.zeros(d)
        return ChaosIndices(zero, zero, zero, zero, 0, 1.0, 1, 1.0, n)
    rng = np.random.default_rng(seed)
    weights = np.array([np.bincount(rng.integers(0, n, n), minlength=n) for _ in range(resamples)])
    variance = float(np.var(y))
    for choice in _choose(unit, y, transforms):
        exponents, target = _fit(unit, y, choice)
        psi = basis(unit, exponents)
        coef = np.linalg.lstsq(psi, target, rcond=None)[0]
        resampled = np.array([_weighted_fit(psi, target, w.astype(float)) for w in weights])
        q2 = 1.0 - choice.error / variance if variance > 0.0 else 1.0
        found = (choice.degree, choice.truncation, len(exponents), q2, n, choice.transform.name)
        involves = exponents > 0
        if choice.transform is IDENTITY:
            s1, st = _indices(coef, involves)
            half = _half_widths(np.array([_indices(c, involves) for c in resampled]))
            return ChaosIndices(s1, half[0], st, half[1], *found)

        def surrogate(points, coef=coef, exponents=exponents, backward=choice.transform.backward):
            flat = basis(points.reshape(-1, d), exponents) @ coef
            return backward(flat).reshape(points.shape[:-1])

        if not np.isfinite(surrogate(saltelli_points(d, 0))).all():
            continue
        s1, st, s1_error, st_error = surrogate_indices(surrogate, d)
        draws = resampled_indices(
            lambda points, e=exponents: basis(points, e), choice.transform.backward, resampled.T, d
        )
        half = _half_widths(draws)
        z = NormalDist().inv_cdf(0.5 + CONFIDENCE / 2.0)
        s1_conf = np.hypot(half[0], z * s1_error)
        st_conf = np.hypot(half[1], z * st_error)
        return ChaosIndices(s1, s1_conf, st, st_conf, *found, float(st_error.max()))
    raise AssertionError("the identity's expansion is always admitted")  # pragma: no cover
