"""The points of a sensitivity design, drawn by SALib in the unit cube of quantiles.

- ``morris``: ``samples`` trajectories of one-at-a-time steps on a grid of
  :data:`MORRIS_LEVELS` levels (``SALib.sample.morris``); ``samples · (d + 1)`` cases for
  ``d`` parameters.
- ``sobol``: Saltelli's scheme on a scrambled Sobol' sequence of ``samples`` base points, a
  power of two (``SALib.sample.sobol``, first-order and total indices, no second-order);
  ``samples · (d + 2)`` cases.

Each parameter's quantile is mapped to its value by its distribution
(:mod:`rearimpact.config.distributions`). SALib is imported only when a design is drawn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

METHODS = ("morris", "sobol")
MORRIS_LEVELS = 4
"""Grid levels of a Morris design (SALib's default; the step is 2/3 of each range)."""
MIN_SAMPLES = {"morris": 2, "sobol": 8}
"""Fewest trajectories (Morris, for a spread σ) and base points (Sobol, for a bootstrap)."""


@dataclass(frozen=True, eq=False)
class Sampling:
    """A drawn sensitivity design.

    Attributes:
        method: ``morris`` or ``sobol``.
        samples: Morris trajectories, or Sobol base points.
        seed: the seed of the draw.
        unit: the points, one row per case, one column per parameter, each a quantile in
            [0, 1].
    """

    method: str
    samples: int
    seed: int
    unit: np.ndarray


def case_count(method: str, samples: int, parameters: int) -> int:
    """The number of cases a design of ``samples`` has for ``parameters`` parameters."""
    return samples * (parameters + (1 if method == "morris" else 2))


def samples_allowed(method: str, samples: int) -> str:
    """Return ``""`` when ``samples`` suits ``method``, else what is allowed."""
    least = MIN_SAMPLES[method]
    if method == "morris" and samples < least:
        return f"allowed: at least {least} Morris trajectories"
    if method == "sobol" and (samples < least or samples & (samples - 1)):
        return f"allowed: a power of two >= {least} Sobol base points (e.g. 64, 256, 1024)"
    return ""


def unit_problem(names: tuple[str, ...]) -> dict:
    """SALib's problem for ``names`` on the unit cube (sampling and analysis share it)."""
    return {"num_vars": len(names), "names": list(names), "bounds": [[0.0, 1.0]] * len(names)}


def draw(method: str, samples: int, seed: int, names: tuple[str, ...]) -> Sampling:
    """Draw the design's points for the parameters ``names`` (checked beforehand)."""
    problem = unit_problem(names)
    if method == "morris":
        from SALib.sample import morris

        unit = morris.sample(problem, samples, num_levels=MORRIS_LEVELS, seed=seed)
    else:
        from SALib.sample import sobol

        unit = sobol.sample(problem, samples, calc_second_order=False, seed=seed)
    return Sampling(method, samples, seed, np.asarray(unit, dtype=float))
