"""The progress utility: silent unless its stream is a terminal, then a tqdm bar."""

from __future__ import annotations

import io

from rearimpact.progress import Bar, PhaseProgress, is_terminal


class FakeTTY(io.StringIO):
    """A captured stream that claims to be a terminal."""

    def isatty(self) -> bool:
        return True


def test_nothing_is_drawn_on_a_stream_that_is_not_a_terminal():
    stream = io.StringIO()
    with Bar(3, "reproduce", unit="run", stream=stream) as bar:
        assert not bar.enabled
        bar.update()
        bar.update(2, postfix="worst residual +1.00 deg")
    phases = PhaseProgress("viano_22deg", stream=stream)
    phases("settling", 0.5)
    phases("event", 1.0)
    phases.close()
    assert stream.getvalue() == ""


def test_log_lines_are_plain_lines_without_a_terminal():
    stream = io.StringIO()
    with Bar(2, "reproduce", stream=stream) as bar:
        bar.write("viano_09deg: done in 1.0 s")
        bar.update()
    assert stream.getvalue() == "viano_09deg: done in 1.0 s\n"


def test_bar_shows_k_of_n_and_the_postfix_on_a_terminal():
    stream = FakeTTY()
    with Bar(3, "reproduce", unit="run", stream=stream) as bar:
        assert bar.enabled
        bar.write("viano_09deg: done in 1.0 s")
        for _ in range(3):
            bar.update(postfix="2 failed")
    text = stream.getvalue()
    assert "viano_09deg: done in 1.0 s\n" in text
    last = text.rstrip("\n").split("\r")[-1]
    assert last.startswith("reproduce: 100%"), last
    assert "3/3" in last and "2 failed" in last and "run" in last, last
    assert text.endswith("\n")


def test_phase_progress_draws_one_bar_per_phase_on_a_terminal():
    stream = FakeTTY()
    progress = PhaseProgress("viano_22deg", stream=stream)
    for phase in ("settling", "event", "recording"):
        for fraction in (0.0, 0.25, 0.5):
            progress(phase, fraction)
    progress.close()
    lines = [line.split("\r")[-1] for line in stream.getvalue().rstrip("\n").split("\n")]
    # a finished phase is drawn at 100 %; the last stays where it stood
    assert [line.split("|")[0] for line in lines] == [
        "viano_22deg settling: 100%",
        "viano_22deg event: 100%",
        "viano_22deg recording:  50%",
    ]


def test_finish_draws_the_last_phase_at_100_percent():
    stream = FakeTTY()
    progress = PhaseProgress("run", stream=stream)
    progress("recording", 0.97)
    progress.finish()
    progress.close()
    assert stream.getvalue().split("\r")[-1].startswith("run recording: 100%|##########|")


def test_phase_progress_clamps_fractions_and_never_moves_back():
    stream = FakeTTY()
    progress = PhaseProgress("run", stream=stream)
    progress("event", 0.6)
    progress("event", 0.2)
    progress.close()
    assert stream.getvalue().split("\r")[-1].startswith("run event:  60%")
    stream = FakeTTY()
    progress = PhaseProgress("run", stream=stream)
    progress("event", 1.7)
    progress.close()
    assert stream.getvalue().split("\r")[-1].startswith("run event: 100%")


def test_closed_or_plain_objects_are_not_terminals():
    closed = io.StringIO()
    closed.close()
    assert not is_terminal(closed)
    assert not is_terminal(object())
    assert is_terminal(FakeTTY())
