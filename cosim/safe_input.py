"""TOML and JSON files (scenarios, sweep files, a run's run.json) read within limits.

A file is opened without blocking (a FIFO gives no data rather than a wait), refused unless
it is a regular file or when its size is over ``max_bytes``, and read up to one byte past
``max_bytes`` (never trusting the size it stated).
Before ``tomllib`` or ``json`` builds anything, one pass over the text (:func:`scan_toml`,
:func:`scan_json`; strings and comments skipped, nothing kept but counters) refuses

* values nested more than ``max_depth`` levels deep: tables, arrays, inline tables and the
  parts of dotted keys and table headers each count one level (``[a.b] c = [1]``: the 1 is
  4 levels deep). ``tomllib`` and ``json`` parse nested arrays by recursion (a
  ``RecursionError`` from about 500 levels); ``tomllib`` takes memory quadratic in a dotted
  key's parts (1.5 GB for a 40 KB key of 20,000 parts, measured);
* more than ``max_items`` items: the separators and brackets that make keys, values and
  tables (``=``, ``,``, ``:``, ``[``, ``{``, a dot in a key or header). Parsing takes memory
  per item, not per byte: up to 1 KB per item of short dotted table headers (999,000 items
  in 2 to 5 MB of headers took 930 to 980 MB with ``tomllib``; in nested empty arrays 36 MB;
  measured), up to 500 bytes per byte of file.

Limits (:mod:`cosim.limits`): keyword arguments of :func:`input_limits`, else the environment
variables ``COSIM_MAX_INPUT_BYTES`` (default 16 MiB; the shipped scenario and sweep files are
1 to 4 KB, a run.json a few KB), ``COSIM_MAX_INPUT_DEPTH`` (default 64; a scenario needs 5)
and ``COSIM_MAX_INPUT_ITEMS`` (default 100,000: a sweep factor listing 100,000 values
written out; the worst file passing takes about 100 MB to parse). The scan itself is linear:
about 0.3 microseconds of CPU per byte at worst.
"""
from __future__ import annotations

import json
import os
import re
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import InputError
from .limits import INPUT_BYTES, INPUT_DEPTH, INPUT_ITEMS

#: Not cosim.no_follow.read_regular: a user's input file may be a link (it is read, never
#: written), and each refusal here is its own message naming the limit's variable.
_OPEN = os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC

#: Strings and comments (skipped), else one structural character of TOML.
_TOML_TOKEN = re.compile(r'''
      """(?:[^"\\]|\\.|"(?!""))*"""(?:"{1,2}(?!"))?
    | \'\'\'(?:[^']|'(?!''))*\'\'\'(?:'{1,2}(?!'))?
    | "(?:[^"\\\n]|\\.)*"
    | '[^'\n]*'
    | \#[^\n]*
    | [\[\]{}.,=\n]
''', re.VERBOSE | re.DOTALL)
#: Strings (skipped), else one structural character of JSON.
_JSON_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{},:]', re.DOTALL)


@dataclass(frozen=True)
class InputLimits:
    """The most one TOML or JSON file may hold: bytes, nesting levels and items."""

    max_bytes: int
    max_depth: int
    max_items: int


def input_limits(max_bytes: int | None = None, max_depth: int | None = None,
                 max_items: int | None = None) -> InputLimits:
    """The limits to apply: the arguments, else the environment, else the defaults.

    Raises
    ------
    InputError
        A limit (argument or environment variable) that is not a whole number > 0.
    """
    return InputLimits(INPUT_BYTES.value(max_bytes), INPUT_DEPTH.value(max_depth),
                       INPUT_ITEMS.value(max_items))


def read_bounded(path: Path, what: str, max_bytes: int, env: str = INPUT_BYTES.env) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes`` of them.

    A file whose size is over the limit is refused before anything is read; the read stops
    one byte past the limit whatever the size said (a file that grew is refused too).

    Parameters
    ----------
    path
        The file (a link to a regular file is read).
    what
        What the file is, for messages (``"TOML scenario file"``).
    max_bytes
        The most it may hold.
    env
        The environment variable setting ``max_bytes``, for messages.

    Raises
    ------
    InputError
        Missing, not a regular file (a folder, FIFO or device), unreadable, or larger than
        ``max_bytes``; the message names the file, its size, the limit and ``env``.
    """
    try:
        fd = os.open(path, _OPEN)
    except FileNotFoundError:
        raise InputError(f"{path}: {what} not found") from None
    except OSError as err:
        raise InputError(f"{path}: cannot read the {what}: {err.strerror or err}") from None
    with os.fdopen(fd, "rb") as file:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise InputError(f"{path}: not a regular file; expected a {what}")
        if info.st_size > max_bytes:
            raise InputError(f"{path}: the {what} is {info.st_size} bytes, more than the limit "
                             f"of {max_bytes} bytes ({env})")
        try:
            data = file.read(max_bytes + 1)
        except OSError as err:
            raise InputError(f"{path}: cannot read the {what}: {err.strerror or err}") from None
    if len(data) > max_bytes:
        raise InputError(f"{path}: the {what} grew past the limit of {max_bytes} bytes "
                         f"({env}) while it was read")
    return data


def _line(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


class _Budget:
    """The depth and item checks of one scan; messages name the file and the line."""

    def __init__(self, label: str, text: str, limits: InputLimits):
        self.label, self.text, self.limits = label, text, limits
        self.items = 0

    def depth(self, levels: int, pos: int) -> None:
        if levels > self.limits.max_depth:
            raise InputError(f"{self.label}: line {_line(self.text, pos)} nests a value "
                             f"{levels} levels deep, more than the limit of "
                             f"{self.limits.max_depth} levels ({INPUT_DEPTH.env})")

    def item(self, pos: int) -> None:
        self.items += 1
        if self.items > self.limits.max_items:
            raise InputError(f"{self.label}: line {_line(self.text, pos)} holds item number "
                             f"{self.items}, more than the limit of {self.limits.max_items} "
                             f"items ({INPUT_ITEMS.env})")


def scan_toml(label: str, text: str, limits: InputLimits) -> None:
    """Refuse the TOML document ``text`` if it nests deeper or holds more items than
    ``limits`` allow (module docstring). Malformed TOML is left to ``tomllib``: where this
    scan and TOML disagree on a malformed file, the scan counts more, never less.

    Raises
    ------
    InputError
        Over a limit; the message names ``label``, the line, the figure, the limit and its
        environment variable.
    """
    budget = _Budget(label, text, limits)
    key, header, value = "key", "header", "value"
    state = key
    table = 0        # levels of the current [table] (of its header's parts, +1 for [[...]])
    level = 0        # levels of the table the key being read goes into
    parts = 0        # dots so far in the key or header being read
    at = 0           # levels of the value being read
    open_: list[tuple[str, int]] = []  # open arrays and inline tables, with their levels
    for token in _TOML_TOKEN.finditer(text):
        c, pos = token.group()[0], token.start()
        if c in "\"'#":
            continue
        if c == "\n":
            if not open_:
                state, level, parts = key, table, 0
        elif c == ".":
            if state != value:  # a dot in a value is in a number or a time
                parts += 1
                budget.item(pos)
                budget.depth(level + parts + 1, pos)
        elif c == "=":
            budget.item(pos)
            if state == key:
                state, at = value, level + parts + 1
                budget.depth(at, pos)
        elif c == "[" and state == key and not open_:
            state, level, parts = header, 0, 0
            budget.item(pos)
            table = 1 + (text.startswith("[[", pos))
        elif c in "[{":
            budget.item(pos)
            open_.append((c, at))
            if c == "[":
                at += 1
                budget.depth(at, pos)
            else:
                state, level, parts = key, at, 0
        elif c == ",":
            budget.item(pos)
            if open_ and open_[-1][0] == "{":
                state, level, parts = key, open_[-1][1], 0
            elif open_:
                state, at = value, open_[-1][1] + 1
        elif c == "]" and state == header:
            table += parts
            budget.depth(table, pos)
            state = value
        elif c in "]}" and open_:
            at = open_.pop()[1]
            state = value
            if open_ and open_[-1][0] == "{":
                level = open_[-1][1]


def scan_json(label: str, text: str, limits: InputLimits) -> None:
    """Refuse the JSON document ``text`` if it nests deeper or holds more items than
    ``limits`` allow (arrays and objects are levels; brackets, commas and colons items).

    Raises
    ------
    InputError
        As :func:`scan_toml`.
    """
    budget = _Budget(label, text, limits)
    depth = 0
    for token in _JSON_TOKEN.finditer(text):
        c, pos = token.group()[0], token.start()
        if c == '"':
            continue
        if c in "[{":
            depth += 1
            budget.depth(depth, pos)
        elif c in "]}":
            depth = max(depth - 1, 0)
            continue
        budget.item(pos)


def _text(path: Path, what: str, data: bytes) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"{path}: not UTF-8 text (byte {err.object[err.start]:#04x} at offset "
                         f"{err.start}); a {what} must be UTF-8") from None


def load_toml(path: Path, what: str, limits: InputLimits | None = None) -> dict[str, Any]:
    """The TOML file ``path`` parsed, once it passes :func:`read_bounded` and :func:`scan_toml`.

    Raises
    ------
    InputError
        As :func:`read_bounded` and :func:`scan_toml`; not UTF-8; malformed TOML.
    """
    limits = limits or input_limits()
    text = _text(path, what, read_bounded(path, what, limits.max_bytes))
    scan_toml(str(path), text, limits)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"{path}: malformed TOML: {err}") from None


def load_json(path: Path, what: str, limits: InputLimits | None = None) -> Any:
    """The JSON file ``path`` parsed, once it passes :func:`read_bounded` and :func:`scan_json`.

    Raises
    ------
    InputError
        As :func:`read_bounded` and :func:`scan_json`; not UTF-8; malformed JSON.
    """
    limits = limits or input_limits()
    text = _text(path, what, read_bounded(path, what, limits.max_bytes))
    scan_json(str(path), text, limits)
    try:
        return json.loads(text)
    except ValueError as err:
        raise InputError(f"{path}: malformed JSON: {err}") from None
