"""Reading a file a user names (text, TOML, JSON): every way it can fail is one line naming the file.

The loaders of robots, worlds, controller configs and trajectories all read through here, each
passing its own error class, so a file that is missing, a directory, not UTF-8, nested too
deeply for the parser or holding an integer too long to convert gives the same kind of message
whichever loader meets it (the standard library raises five different exceptions for these).
"""
from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path


def read_text(path, name: str, error: type[Exception]) -> str:
    """The file's text as UTF-8; error(one line) when it cannot be read as such."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(f"{name}: no such file") from None
    except IsADirectoryError:
        raise error(f"{name}: is a directory, not a file") from None
    except UnicodeDecodeError as exc:
        raise error(f"{name}: not valid UTF-8 (byte 0x{exc.object[exc.start]:02x} at offset {exc.start})") from None
    except OSError as exc:
        raise error(f"{name}: cannot read: {exc.strerror or exc}") from None


def _parse_problem(exc: Exception, text: str) -> str | None:
    """The one-line reason for a parser's RecursionError or integer-length ValueError, else None."""
    if isinstance(exc, RecursionError):
        return "nested too deeply to read"
    digits = re.search(r"has (\d+) digits", str(exc))
    if not (isinstance(exc, ValueError) and digits):
        return None
    where = ""
    long_run = re.search(r"\d{%s}" % digits.group(1), text)
    if long_run is not None:
        before = text[text.rfind("\n", 0, long_run.start()) + 1:long_run.start()]
        key = before.partition("=")[0].strip() if "=" in before else ""
        where = f" at line {text.count(chr(10), 0, long_run.start()) + 1}" + (f" ({key})" if key else "")
    return f"an integer of {digits.group(1)} digits{where} is far beyond any value it may hold"


def parse_json(text: str, name: str, error: type[Exception]):
    """JSON, with NaN and infinities passed on as floats for the caller's range checks."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{name}: not JSON ({exc.msg} at line {exc.lineno})") from None
    except (RecursionError, ValueError) as exc:
        problem = _parse_problem(exc, text)
        if problem is None:
            raise
        raise error(f"{name}: {problem}") from None


def parse_toml(text: str, name: str, error: type[Exception], syntax=None) -> dict:
    """TOML; syntax(exc) words a syntax error (default: tomllib's message on one line)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        detail = syntax(exc) if syntax is not None else " ".join(str(exc).split())
        raise error(f"{name}: not valid TOML: {detail}") from None
    except (RecursionError, ValueError) as exc:
        problem = _parse_problem(exc, text)
        if problem is None:
            raise
        raise error(f"{name}: {problem}") from None


def load_toml(path, name: str, error: type[Exception], syntax=None) -> dict:
    return parse_toml(read_text(path, name, error), name, error, syntax)
