"""Every subcommand's ``--help`` says what it does and shows an example that parses."""

from __future__ import annotations

import argparse
import shlex

import pytest

from rearimpact.cli import COMMANDS, build_parser

PARSER = build_parser()
SUBCOMMANDS = next(a for a in PARSER._actions if isinstance(a, argparse._SubParsersAction)).choices


def test_every_subcommand_has_a_description_and_an_example():
    assert set(COMMANDS) == set(SUBCOMMANDS)


@pytest.mark.parametrize("name", sorted(SUBCOMMANDS))
def test_help_shows_the_description_and_the_example(name):
    text = SUBCOMMANDS[name].format_help()
    description, example = COMMANDS[name]
    assert " ".join(description.split()) in " ".join(text.split())
    assert f"example:\n  {example}" in text


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_each_example_line_is_a_command_the_parser_accepts(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for line in COMMANDS[name][1].splitlines():
        words = shlex.split(line.strip())
        assert words[:2] == ["rearimpact", name]
        for word in words[2:]:  # the files an example names exist where it is run
            if word.endswith((".toml", ".urdf")) and not word.startswith("-"):
                (tmp_path / word).write_text("")
        args = PARSER.parse_args(words[1:])
        assert args.command == name
