"""Write ``occupant_50m.urdf``: a 50th-percentile adult male of Hybrid III size, 15 links.

Run ``python urdf/make_occupant_50m.py`` to regenerate the file next to this script; the
output is deterministic, so a regenerated file is byte-identical to the committed one.
The generator is :mod:`rearimpact.model.occupant_generator`, its assumed dimensions (each
with its source or assumption) are in :mod:`rearimpact.model.anthropometry`; this script
writes the reference occupant :data:`~rearimpact.model.anthropometry.REFERENCE`.
"""

from pathlib import Path

from rearimpact.model.anthropometry import REFERENCE
from rearimpact.model.occupant_generator import urdf_text


def main() -> None:
    """Write ``occupant_50m.urdf`` next to this script."""
    out = Path(__file__).with_name("occupant_50m.urdf")
    out.write_text(urdf_text(REFERENCE), encoding="utf-8")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
