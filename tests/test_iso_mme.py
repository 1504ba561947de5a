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


SAMPLES = np.arange(501) * 1e-4
"""The sample times [s] of ``synthetic(duration=0.05)``."""
EXPECTED = {
    "11HEAD000000ACX0": ("m/(s*s)", bump(SAMPLES, A_HEAD, S_HEAD, T_HEAD)[0]),
    "11THSP010000ACX0": ("m/(s*s)", bump(SAMPLES, A_T1, 0.0, T_T1)[0]),
    "11NECKUP0000FOX0": ("N", F0 * bump(SAMPLES, 1.0, S_LOAD, T_LOAD)[0]),
    "11NECKUP0000MOY0": ("Nm", -M0 * bump(SAMPLES, 1.0, S_LOAD, T_LOAD)[0]),
    "10SLED000000ACX0": ("m/(s*s)", np.zeros_like(SAMPLES)),
}
"""Channels of the synthetic result by code, with their ISO/TS 13499 unit and closed-form
half-sines (helpers.results.bump): head 40 m/s² and T1 100 m/s² over 100 ms from t = 0,
upper-neck shear 300 N from 40 ms. The result records no occupant: dummy field 00 (not
defined), not VH."""


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """``(folder, mme, files)``: where ``synthetic(duration=0.05)`` was written, the .mme file
    returned, and the channel files by code as the channel list names them (parsed by hand,
    not by our reader)."""
    folder = tmp_path_factory.mktemp("written") / "iso"
    mme = write_iso_mme(synthetic(duration=0.05), folder)
    channel_list, _ = _parse(folder / "Channel" / "synthetic.chn")
    files = {
        value.split(" / ")[0]: folder / "Channel" / f"synthetic.{key[-3:]}"
        for key, value in channel_list.items()
        if key.startswith("Name of channel")
    }
    assert channel_list["Number of channels"] == str(len(files))
    return folder, mme, files


def test_the_mme_file_is_named_after_the_result_in_edition_1_6(written):
    folder, mme, _ = written
    assert mme == folder / "synthetic.mme"
    assert _parse(mme)[0]["Data format edition number"] == "1.6"


def test_the_channel_list_names_fifteen_files(written):
    assert len(written[2]) == 15


@pytest.mark.parametrize("code", EXPECTED)
def test_a_channel_header_states_its_code_unit_and_sampling(written, code):
    header, _ = _parse(written[2][code])
    assert (header["Channel code"], header["Unit"]) == (code, EXPECTED[code][0])
    assert float(header["Sampling interval"]) == 1e-4
    assert float(header["Time of first sample"]) == 0.0
    assert header["Number of samples"] == "501"


@pytest.mark.parametrize("code", EXPECTED)
def test_a_channel_holds_its_closed_form_values(written, code):
    """Ten significant digits are written: relative round-off 5e-10."""
    np.testing.assert_allclose(
        _parse(written[2][code])[1], EXPECTED[code][1], rtol=1e-9, atol=1e-12
    )


def test_the_time_of_maximum_is_the_head_bumps_last_sample(written):
    """The head bump rises until 50 ms, the last sample."""
    assert float(_parse(written[2]["11HEAD000000ACX0"])[0]["Time of maximum value"]) == 0.05


def test_our_reader_reads_the_numbers_written(written):
    folder, _, files = written
    read = read_iso_mme(folder)
    assert set(read.channels) == set(files)
    for code in EXPECTED:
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
