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

from rearimpact.cli import main
from rearimpact.exceptions import ChannelError
from rearimpact.iso_mme import ISO_MME_CHANNELS, read_iso_mme, write_iso_mme
from tests.test_injury import synthetic


def test_codes_are_sixteen_characters_and_unique():
    codes = [s.code for s in ISO_MME_CHANNELS]
    assert len(set(codes)) == len(codes)
    assert all(re.fullmatch(r"[0-9A-Z]{16}", c) for c in codes)
    by_channel = {s.channel: s.code for s in ISO_MME_CHANNELS}
    assert by_channel["head_cg_ax_m_s2"] == "11HEAD0000VHACX0"
    assert by_channel["upper_neck_my_Nm"] == "11NECKUP00VHMOY0"


def test_round_trip(tmp_path):
    result = synthetic(duration=0.05)
    mme = write_iso_mme(result, tmp_path / "iso")
    assert mme == tmp_path / "iso" / "synthetic.mme"
    assert (tmp_path / "iso" / "Channel" / "synthetic.chn").is_file()
    test = read_iso_mme(tmp_path / "iso")
    assert test.info["Data format edition number"] == "1.6"
    # the synthetic result records no occupant: its channels carry dummy field 00 (not
    # defined) where the 50th-male table says VH; the sled and head restraint keep theirs
    exported = {s.code.replace("VH", "00") if s.code[10:12] == "VH" else s.code: s
                for s in ISO_MME_CHANNELS
                if s.channel in result.channels or s.channel == "sled_acceleration"}
    assert set(test.channels) == set(exported)
    for code, channel in test.channels.items():
        spec = exported[code]
        expected = (result.sled[:, 2] if spec.channel == "sled_acceleration"
                    else result.channels[spec.channel])
        # ten significant digits are written: relative round-off 5e-10
        assert channel.values == pytest.approx(expected, rel=1e-9, abs=1e-12), code
        assert channel.time == pytest.approx(result.time, abs=1e-12)
        assert channel.unit == spec.unit
        assert channel.info["Number of samples"] == str(result.time.size)


def test_non_finite_channel_is_named(tmp_path):
    result = synthetic(duration=0.05)
    result.channels["upper_neck_fx_N"][3] = np.inf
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
