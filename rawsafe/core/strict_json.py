"""The byte format of rawsafe's trusted JSON (certificates, episode logs): a strict reader and one canonical
writer.  numpy-free, standard library only.

**Numbers are decided as written.**  A JSON number is kept as the text it was written in
(:class:`Number`), never as the double a parser rounds it to: :func:`rawsafe.core.schema.number` accepts
it only when its decimal value *is* a double exactly ("0.5", "-9", "1.00000000000000002E-300" with every
digit), so "-8.9999999999999999999" or "1e-400" is refused, not read as -9.0 or 0.0.  The writer
(:func:`encode`) writes every double as its exact decimal expansion, so everything rawsafe writes reads
back bit for bit.

**The reader refuses, naming the place:** a number that is not a double exactly (anywhere, so also in
fields that are only recorded), duplicate keys (``{"a": 1, "a": 2}`` -- which value would count?),
NaN / Infinity, nesting deeper than :data:`MAX_DEPTH`, and anything that is not one JSON text.

**Canonical text** (:func:`encode`): objects with their keys sorted by code point, no white space, strings
as ``json.dumps(ensure_ascii=False)`` writes them (UTF-8, control characters and ``"`` ``\\`` escaped), ints
in decimal ("-0", the one other spelling of an integer JSON allows, as written: :class:`Integer`), doubles as
their exact decimal with a ``.`` or an exponent (so a double never reads back as an int), :class:`Number` as
written, true / false / null.  A text is canonical iff ``encode(decode(text)) == text``.
"""

from __future__ import annotations

import json
import math
from decimal import Decimal
from typing import Any

from ..errors import InvalidArgument

#: deepest nesting of arrays and objects a trusted document may have (certificates need 4)
MAX_DEPTH = 32


class Number:
    """A JSON number exactly as written (a float literal: with a fraction or an exponent)."""

    __slots__ = ("text",)

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Number) and other.text == self.text

    def __hash__(self) -> int:
        return hash(self.text)


class Integer(int):
    """A JSON integer written other than as its canonical decimal: "-0", which JSON allows and which is 0 exactly
    (it reads and compares as 0 and writes back as written)."""

    def __new__(cls, text: str) -> Integer:
        self = super().__new__(cls, int(text))
        self.text = text
        return self

    def __repr__(self) -> str:
        return self.text


def exact_text(x: float) -> str:
    """The exact decimal expansion of a finite double, as a JSON float literal ("0.5", "-0.0", "1E+22" style
    exponents for very large or small magnitudes)."""
    if not math.isfinite(x):
        raise InvalidArgument("value", f"{x!r} cannot be written in a trusted JSON document")
    text = str(Decimal(x))
    if "E" not in text and "." not in text:
        text += ".0"                     # 2.0 -> "2.0", -0.0 -> "-0.0": a double stays a float literal
    return text


def encode(value: Any) -> str:
    """The canonical text of ``value`` (dicts with str keys, lists, tuples, str, int, float, bool, None,
    Number; numpy scalars are not accepted: convert them first)."""
    if value is None:
        return "null"
    if value is True:
        return "true"
    if value is False:
        return "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, Integer):
        return value.text
    if isinstance(value, int):
        return str(int(value))
    if isinstance(value, float):
        return exact_text(value)
    if isinstance(value, Number):
        return value.text
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(encode(v) for v in value) + "]"
    if isinstance(value, dict):
        for k in value:
            if not isinstance(k, str):
                raise InvalidArgument("key", f"object keys must be strings, got {k!r}")
        return "{" + ",".join(json.dumps(k, ensure_ascii=False) + ":" + encode(value[k]) for k in sorted(value)) + "}"
    raise InvalidArgument("value", f"a {type(value).__name__} cannot be written in a trusted JSON document")


def decode(text: str, where: str) -> Any:
    """One JSON text, read strictly (see the module docstring); InvalidArgument names ``where``."""
    try:
        value = json.loads(text, parse_float=_exact_number, parse_int=_exact_int, parse_constant=_refuse_constant,
                           object_pairs_hook=_unique)
    except _Refused as exc:
        raise InvalidArgument(where, str(exc)) from None
    except RecursionError:
        raise InvalidArgument(where, f"is nested deeper than {MAX_DEPTH} levels") from None
    except ValueError as exc:
        raise InvalidArgument(where, f"is not JSON ({str(exc)[:80]})") from None
    if _depth(value) > MAX_DEPTH:
        raise InvalidArgument(where, f"is nested deeper than {MAX_DEPTH} levels")
    return value


class _Refused(Exception):
    pass


def exact_double(value: Decimal) -> float | None:
    """The double a decimal value is exactly, or None when a parser would have to round it (the one rule for
    every number of a trusted document)."""
    try:
        x = float(value)
    except OverflowError:
        return None
    return x if math.isfinite(x) and Decimal(x) == value else None     # Decimal(float) is exact: so is ==


def _exact_number(text: str) -> Number:
    try:
        exact = exact_double(Decimal(text))
    except ArithmeticError:              # an exponent beyond even Decimal's range
        exact = None
    if exact is None:
        raise _Refused(f"the number {text[:40]} is not exactly a double (the nearest is {float(text)!r}): every "
                       "number must be written as a double's exact decimal")
    return Number(text)


def _exact_int(text: str) -> int:
    if len(text) > 400:      # beyond every double (and int() of a huge text is slow)
        raise _Refused(f"the integer of {len(text)} digits lies beyond the double range")
    return Integer(text) if text == "-0" else int(text)


def _refuse_constant(name: str) -> Any:
    raise _Refused(f"{name} is not a number (only finite numbers are allowed)")


def _unique(pairs: list[tuple[str, Any]]) -> dict:
    out: dict = {}
    for k, v in pairs:
        if k in out:
            raise _Refused(f"the key {k!r} appears twice in one object (which value would count?)")
        out[k] = v
    return out


def _depth(value: Any) -> int:
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, (list, dict)):
            deepest = max(deepest, d)
            if d <= MAX_DEPTH:
                stack.extend((c, d + 1) for c in (v.values() if isinstance(v, dict) else v))
    return deepest
