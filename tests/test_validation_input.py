"""Unreadable validation CSVs (reproduce --validation) are one line naming the file."""

import pytest

from rearimpact.exceptions import RearImpactError
from rearimpact.paper.validation import read_curve

HEADER = (
    "# source: synthetic\n# figure: Huang 1998 Fig 7\n# scenario: viano_22deg\n"
    "# channel: chest_rotation_deg\n# units: deg\n# digitiser: test\n"
)


@pytest.mark.parametrize(
    "body, fault",
    [
        (HEADER.encode() + b"time_s,value\n0.0,1.0\n0.1,caf\xe9\n", "not UTF-8"),
        (HEADER.encode() + b"time_s,value\n0.0," + b"1" * 140_000 + b"\n0.1,2\n", "field larger"),
        (HEADER.encode() + b"time_s,value\n0.0,1.0,3\n0.1,2\n", "not two numbers"),
    ],
)
def test_a_bad_curve_file_is_one_line_naming_it(tmp_path, body, fault):
    path = tmp_path / "curve.csv"
    path.write_bytes(body)
    with pytest.raises(RearImpactError) as info:
        read_curve(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and fault in message and "\n" not in message


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "curve.csv"
    path.write_bytes(b"\xef\xbb\xbf" + HEADER.encode() + b"time_s,value\n0.0,1.0\n0.1,2.0\n")
    assert read_curve(path).header["units"] == "deg"
