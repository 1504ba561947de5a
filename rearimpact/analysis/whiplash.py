"""The whiplash seat assessment of one run: one table in the style of the consumer tests.

Euro NCAP and IIHS rate a seat on the occupant's neck criteria, the head's rebound, how
early the head restraint meets the head and how far the seatback opens. :func:`assess`
gathers, for a result:

==========================  ==============================================  ========  ======
row                         from                                            filter    window
==========================  ==============================================  ========  ======
NIC                         injury criteria (:mod:`.injury`)                CFC 60    W
Nkm                         injury criteria                                 CFC 600   W
T1 x-acceleration           injury criteria                                 CFC 60    W
upper_neck fx max / min     injury criteria (shear, J211 axes)              CFC 600   W
upper_neck fz max / min     injury criteria (tension +, J211 axes)          CFC 600   W
head rebound velocity       injury criteria                                 none      record
T-HRC start / end           injury criteria, headrest force > 1 N           none      record
seatback dynamic opening    injury criteria (seat)                          none      record
seatback permanent set      injury criteria (seat)                          none      record
==========================  ==============================================  ========  ======

W is the Euro NCAP whiplash window of :mod:`rearimpact.analysis.injury`. The seatback rows
have values only for a yielding seatback (``[seat.recliner]``); for a rigid one they are
listed as not available (:data:`RIGID`).
"""

from __future__ import annotations

from dataclasses import dataclass

from rearimpact.analysis.injury import CriterionValue, injury_criteria
from rearimpact.results.result import Result

ROWS = (
    "NIC",
    "Nkm",
    "T1 x-acceleration",
    "upper_neck fx max",
    "upper_neck fx min",
    "upper_neck fz max",
    "upper_neck fz min",
    "head rebound velocity",
    "T-HRC start",
    "T-HRC end",
)
"""The injury criteria the assessment lists, in its order."""
SEATBACK_ROWS = ("seatback dynamic opening", "seatback permanent set")
"""The seatback rows, in their order."""
RIGID = "a rigid seatback (no [seat.recliner]): it neither opens nor keeps a set"
"""Why a rigid seat's result has no seatback rows."""


@dataclass(frozen=True)
class WhiplashAssessment:
    """The rows of one run's whiplash seat assessment.

    Attributes:
        rows: the criteria by name, in the order of the module docstring's table.
        unavailable: rows that could not be computed, with the reason.
    """

    rows: dict[str, CriterionValue]
    unavailable: dict[str, str]

    def lines(self) -> list[str]:
        """Return the table: a heading, one line per row, then the unavailable ones."""
        lines = ["whiplash seat assessment (value, time, filter and window):"]
        lines += [row.line() for row in self.rows.values()]
        lines += [f"  {name:<26} not available: {why}" for name, why in self.unavailable.items()]
        return lines


def assess(result: Result) -> WhiplashAssessment:
    """Return the whiplash seat assessment of ``result`` (see the module docstring)."""
    criteria = injury_criteria(result)
    rows = {name: criteria.values[name] for name in ROWS + SEATBACK_ROWS if name in criteria.values}
    unavailable = {name: _reason(criteria.unavailable, name) for name in ROWS if name not in rows}
    unavailable |= {name: RIGID for name in SEATBACK_ROWS if name not in rows}
    return WhiplashAssessment(rows, unavailable)


def _reason(unavailable: dict[str, str], name: str) -> str:
    """Return why the criterion ``name`` is missing (a section's peaks share one reason)."""
    section = f"{name.split(' ')[0]} loads"
    if name in unavailable or section in unavailable:
        return unavailable.get(name, unavailable.get(section))
    return "no head-restraint contact" if name.startswith("T-HRC") else "not computed"
