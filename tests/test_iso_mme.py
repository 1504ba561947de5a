"""ISO-MME export: layout, codes, round trip through the reader and the CLI.

The peer reader pyisomme (PyPI) pins numpy 1.26 / scipy 1.12 / matplotlib 3.7, so it does
not install beside this project's dependencies; the round trip uses the module's own small
reader, and the layout is the one pyisomme's reader expects (checked by hand with it in a
separate environment).
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from helpers.results import (
    A_HEAD,
    A_T1,
    F0,
    M0,
    S_HEAD,
    S_LOAD,
    T_HEAD,
    T_LOAD,
    T_T1,
    bump,
    synthetic,
    with_sample,
)

from rearimpact.cli import main
from rearimpact.exceptions import ChannelError
from rearimpact.io.iso_mme import ISO_MME_CHANNELS, read_iso_mme, write_iso_mme


def test_codes_are_sixteen_characters_and_unique():
    codes = [s.code for s in ISO_MME_CHANNELS]
    assert len(set(codes)) == len(codes)
    assert all(re.fullmatch(r"[0-9A-Z]{16}", c) for c in codes)
    by_channel = {s.channel: s.code for s in ISO_MME_CHANNELS}
    assert by_channel["head_cg_ax_m_s2"] == "11HEAD0000VHACX0"
    assert by_channel["upper_neck_my_Nm"] == "11NECKUP00VHMOY0"


def _parse(path):
    """Split an ISO-MME file by hand: ``key :value`` header lines, then one number a line."""
    header, values = {}, []
    for line in path.read_text().splitlines():
        key, colon, value = line.partition(":")
        if colon:
            header[key.strip()] = value.strip()
        else:
            values.append(float(line))
    return header, np.array(values)


def test_written_files_hold_the_analytic_channels_in_iso_units(tmp_path):
    """The files, parsed by hand rather than by our reader, hold the synthetic result's
    closed-form half-sines (test_injury.bump): head 40 m/s² and T1 100 m/s² over 100 ms
    from t = 0, upper-neck shear 300 N from 40 ms; ten significant digits are written
    (relative round-off 5e-10). Units are the ISO/TS 13499 strings, e.g. ``m/(s*s)``."""
    result = synthetic(duration=0.05)
    mme = write_iso_mme(result, tmp_path / "iso")
    assert mme == tmp_path / "iso" / "synthetic.mme"
    info, _ = _parse(mme)
    assert info["Data format edition number"] == "1.6"
    channel_list, _ = _parse(tmp_path / "iso" / "Channel" / "synthetic.chn")
    files = {value.split(" / ")[0]: tmp_path / "iso" / "Channel" / f"synthetic.{key[-3:]}"
             for key, value in channel_list.items() if key.startswith("Name of channel")}
    assert channel_list["Number of channels"] == str(len(files)) == "15"
    t = np.arange(501) * 1e-4
    # the synthetic result records no occupant: dummy field 00 (not defined), not VH
    expected = {
        "11HEAD000000ACX0": ("m/(s*s)", bump(t, A_HEAD, S_HEAD, T_HEAD)[0]),
        "11THSP010000ACX0": ("m/(s*s)", bump(t, A_T1, 0.0, T_T1)[0]),
        "11NECKUP0000FOX0": ("N", F0 * bump(t, 1.0, S_LOAD, T_LOAD)[0]),
        "11NECKUP0000MOY0": ("Nm", -M0 * bump(t, 1.0, S_LOAD, T_LOAD)[0]),
        "10SLED000000ACX0": ("m/(s*s)", np.zeros_like(t)),
    }
    for code, (unit, values) in expected.items():
        header, written = _parse(files[code])
        assert header["Channel code"] == code
        assert header["Unit"] == unit, code
        assert float(header["Sampling interval"]) == 1e-4
        assert float(header["Time of first sample"]) == 0.0
        assert header["Number of samples"] == "501"
        np.testing.assert_allclose(written, values, rtol=1e-9, atol=1e-12, err_msg=code)
    # the head bump peaks at 50 ms, the last sample
    assert float(_parse(files["11HEAD000000ACX0"])[0]["Time of maximum value"]) == 0.05
    # our reader sees the same numbers
    read = read_iso_mme(tmp_path / "iso")
    assert set(read.channels) == set(files)
    for code in expected:
        np.testing.assert_array_equal(read.channels[code].values, _parse(files[code])[1])


def test_non_finite_channel_is_named(tmp_path):
    result = with_sample(synthetic(duration=0.05), "upper_neck_fx_N", 3, np.inf)
    with pytest.raises(ChannelError, match="upper_neck_fx_N"):
        write_iso_mme(result, tmp_path)


def test_cli_export(tmp_path, capsys):
    synthetic(duration=0.05).save(tmp_path / "run")
    assert main(["export", str(tmp_path / "run"), "--iso-mme", str(tmp_path / "iso")]) == 0
    out = capsys.readouterr().out
    assert "ISO-MME" in out and "synthetic.mme" in out
    assert len(read_iso_mme(tmp_path / "iso").channels) > 10


def test_cli_export_of_a_missing_result(tmp_path, capsys):
    assert main(["export", str(tmp_path / "nothing"), "--iso-mme", str(tmp_path / "o")]) == 2
    assert "no saved result" in capsys.readouterr().err
