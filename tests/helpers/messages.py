"""Checks of an error message: one line, naming what it must."""


def one_line(message: str, *parts: str) -> str:
    """Check ``message`` is one line holding every one of ``parts``; return it."""
    assert len(message.splitlines()) == 1, f"not one line: {message!r}"
    for part in parts:
        assert part in message, f"{part!r} not in {message!r}"
    return message
