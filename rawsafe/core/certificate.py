"""JSON certificates of monitor verdicts, and their independent re-verification.

A certificate records every input of a verdict as exact values (the exact decimal expansion of each
double, e.g. "0.1000000000000000055511151231257827021181583404541015625"), every check with its
margin, and the verdict.  :func:`verify_certificate` validates it against a strict schema (every
field required, of its type, nothing unknown; a violation raises InvalidArgument naming the field),
then re-decides every check from what the certificate proves: the body's vertices and each motion's
geometry are recomputed from the recorded footprint, poses and motions (the recorded ones must
agree with them within POSE_ROUNDING_M, else that is a problem too), continuity is re-decided from
the recorded motions, and every recorded check must have the re-decided outcome.

Schema (version 2): ``format``, ``version``, ``kind`` ("step" | "transition" | "motion"),
``ellipse`` {P, q, r}, ``footprint`` [[x, y], ...], ``checks`` [{name, passed, margin, unit, exact,
detail}], ``exact_checks`` [names], ``verdict`` ("safe" | "unsafe"); a step adds ``pose`` [x, y, theta],
``vertices``, ``obstacles``; a transition ``pose``, ``vertices``, ``next_ellipse``; a motion
``motions`` [{kind, start, length, gear[, steer, turning_radius]}] and ``geometries`` [{kind,
vertices, direction, length} | {kind, vertices, centre, sense, pieces, half_tan}].  Numbers are
decimal strings that denote a double exactly, or JSON numbers.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidArgument
from .checks import Check, Verdict, step_checks, transition_checks
from .ellipse import Ellipse
from .footprint import Footprint, Pose
from .motion import ArcMotion, LineMotion, Motion, motion_to_dict
from .motion_check import (
    POSE_ROUNDING_M,
    ArcGeometry,
    LineGeometry,
    continuity_check,
    decide_geometry,
    motion_geometry,
)
from .validate import require_type

FORMAT = "rawsafe-certificate"
VERSION = 2
KINDS = ("step", "transition", "motion")
#: arcs are checked in at most four pieces (rawsafe.core.motion_check)
MAX_PIECES = 4


def exact_decimal(x: float) -> str:
    """The exact decimal expansion of a double (lossless, human-readable)."""
    x = float(x)
    if not math.isfinite(x):
        raise InvalidArgument("value", f"{x!r} cannot appear in a certificate")
    return format(Decimal(x), "f") if abs(x) >= 1e-30 or x == 0 else str(Decimal(x))


def _enc(value: Any) -> Any:
    if isinstance(value, np.ndarray) and value.ndim == 2 and value.dtype.kind == "f":  # point lists: the bulk
        return [[exact_decimal(x) for x in row] for row in value.tolist()]
    if isinstance(value, np.ndarray):
        return _enc(value.tolist())
    if isinstance(value, (list, tuple)):
        return [_enc(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return exact_decimal(float(value))
    return value


def certificate(verdict: Verdict) -> dict:
    """The JSON-ready certificate of a monitor verdict."""
    require_type(verdict, Verdict, "verdict")
    inp = verdict.inputs
    out: dict[str, Any] = {"format": FORMAT, "version": VERSION, "kind": verdict.kind}
    for key in ("ellipse", "next_ellipse"):
        if key in inp:
            e: Ellipse = inp[key]
            out[key] = {"P": _enc(e.P), "q": _enc(e.q), "r": _enc(e.r)}
    out["footprint"] = _enc(inp["footprint"].vertices)
    if "pose" in inp:
        out["pose"] = _enc(list(inp["pose"].as_tuple()))
        out["vertices"] = _enc(inp["vertices"])
    if "obstacles" in inp:
        out["obstacles"] = _enc(inp["obstacles"])
    if "motions" in inp:
        out["motions"] = [{k: _enc(v) for k, v in motion_to_dict(m).items()} for m in inp["motions"]]
        out["geometries"] = [_enc_geometry(g) for g in inp["geometries"]]
    out["checks"] = [c.to_dict() for c in verdict.checks]
    out["exact_checks"] = list(verdict.exact_checks)
    out["verdict"] = "safe" if verdict.safe else "unsafe"
    return out


def _enc_geometry(g: LineGeometry | ArcGeometry) -> dict:
    if isinstance(g, LineGeometry):
        return {"kind": "line", "vertices": _enc(g.vertices), "direction": _enc(g.direction), "length": _enc(g.length)}
    return {"kind": "arc", "vertices": _enc(g.vertices), "centre": _enc(g.centre), "sense": g.sense,
            "pieces": g.pieces, "half_tan": _enc(g.half_tan)}


# ----------------------------------------------------------------------------- the schema
def _num(value: Any, field: str) -> float:
    """One recorded number: a JSON number, or a decimal string that denotes a double exactly."""
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise InvalidArgument(field, f"must be a number or a decimal string, got {_show(value)}")
    if isinstance(value, float):  # a JSON number already denotes a double
        if not math.isfinite(value):
            raise InvalidArgument(field, f"must be finite, got {value!r}")
        return value
    if isinstance(value, str) and len(value) > 1100:   # the longest exact expansion of a double has ~1080
        raise InvalidArgument(field, f"is a {len(value)}-character string, longer than any double's expansion")
    try:
        dec = Decimal(value)    # an int of any size, or a string
    except (InvalidOperation, ValueError):
        raise InvalidArgument(field, f"is not a decimal number: {_show(value)}") from None
    if not dec.is_finite():
        raise InvalidArgument(field, f"must be finite, got {_show(value)}")
    x = float(dec)
    if not math.isfinite(x) or Decimal(x) != dec:  # Decimal(float) is exact, so is the comparison
        raise InvalidArgument(field, f"{_show(value)} is not exactly a double")
    return x


def _show(value: Any) -> str:
    if isinstance(value, int) and abs(value) > 10**50:
        return f"an integer of {value.bit_length()} bits"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _arr(value: Any, field: str, shape: tuple[int | None, ...]) -> np.ndarray:
    def walk(v: Any, path: str, depth: int) -> Any:
        if depth == len(shape):
            return _num(v, path)
        if not isinstance(v, list) or (shape[depth] is not None and len(v) != shape[depth]):
            raise InvalidArgument(path, f"must be a list of length {shape[depth] or 'n'}, got {_show(v)}")
        return [walk(x, f"{path}[{i}]", depth + 1) for i, x in enumerate(v)]

    arr = np.array(walk(value, field, 0), dtype=float)
    return arr.reshape((0,) + tuple(s or 0 for s in shape[1:])) if arr.size == 0 else arr


def _object(value: Any, field: str, required: set[str], optional: set[str] = frozenset()) -> dict:
    """``value`` as a JSON object with exactly the ``required`` keys (and some ``optional`` ones)."""
    if not isinstance(value, dict):
        raise InvalidArgument(field, f"must be a JSON object, got {_show(value)}")
    missing = sorted(required - set(value))
    if missing:
        raise InvalidArgument(f"{field}.{missing[0]}" if field else missing[0], "is missing from the certificate")
    unknown = sorted(set(value) - required - optional)
    if unknown:
        where = f"{field}.{unknown[0]}" if field else unknown[0]
        known = ", ".join(sorted(required | optional))
        raise InvalidArgument(where, f"is not a certificate field here (known: {known})")
    return value


def _one_of(value: Any, field: str, allowed: tuple) -> Any:
    if isinstance(value, bool) or value not in allowed:
        raise InvalidArgument(field, f"must be one of {list(allowed)}, got {_show(value)}")
    return value


def _typed(value: Any, field: str, kind: type) -> Any:
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise InvalidArgument(field, f"must be a {kind.__name__}, got {_show(value)}")
    return value


def _ellipse(value: Any, field: str) -> Ellipse:
    e = _object(value, field, {"P", "q", "r"})
    P, q, r = _arr(e["P"], f"{field}.P", (2, 2)), _arr(e["q"], f"{field}.q", (2,)), _num(e["r"], f"{field}.r")
    try:
        return Ellipse(P, q, r)
    except InvalidArgument as exc:
        raise InvalidArgument(f"{field}.{exc.field}", str(exc).split(": ", 1)[-1]) from None


def _pose(value: Any, field: str) -> Pose:
    x, y, theta = _arr(value, field, (3,))
    try:
        return Pose(x, y, theta)
    except InvalidArgument as exc:
        raise InvalidArgument(field, str(exc)) from None


def _motion(value: Any, field: str) -> Motion:
    kind = _one_of(value.get("kind") if isinstance(value, dict) else None, f"{field}.kind", ("line", "arc"))
    base = {"kind", "start", "length", "gear"}
    d = _object(value, field, base | ({"steer", "turning_radius"} if kind == "arc" else set()))
    pose, length = _pose(d["start"], f"{field}.start"), _num(d["length"], f"{field}.length")
    gear = _one_of(d["gear"], f"{field}.gear", (1, -1))
    try:
        if kind == "line":
            return LineMotion(pose, length, gear)
        return ArcMotion(pose, length, gear, _one_of(d["steer"], f"{field}.steer", (1, -1)),
                         _num(d["turning_radius"], f"{field}.turning_radius"))
    except InvalidArgument as exc:
        raise InvalidArgument(f"{field}.{exc.field}", str(exc).split(": ", 1)[-1]) from None


def _geometry(value: Any, field: str, n: int) -> LineGeometry | ArcGeometry:
    kind = _one_of(value.get("kind") if isinstance(value, dict) else None, f"{field}.kind", ("line", "arc"))
    if kind == "line":
        d = _object(value, field, {"kind", "vertices", "direction", "length"})
        return LineGeometry(_arr(d["vertices"], f"{field}.vertices", (n, 2)),
                            _arr(d["direction"], f"{field}.direction", (2,)), _num(d["length"], f"{field}.length"))
    d = _object(value, field, {"kind", "vertices", "centre", "sense", "pieces", "half_tan"})
    pieces = _typed(d["pieces"], f"{field}.pieces", int)
    if not 1 <= pieces <= MAX_PIECES:
        raise InvalidArgument(f"{field}.pieces", f"must lie in 1..{MAX_PIECES}, got {pieces}")
    return ArcGeometry(_arr(d["vertices"], f"{field}.vertices", (n, 2)), _arr(d["centre"], f"{field}.centre", (2,)),
                       _one_of(d["sense"], f"{field}.sense", (1, -1)), pieces, _num(d["half_tan"], f"{field}.half_tan"))


def _recorded_checks(value: Any) -> list[tuple[str, bool]]:
    if not isinstance(value, list):
        raise InvalidArgument("checks", f"must be a list, got {_show(value)}")
    out = []
    for i, c in enumerate(value):
        f = f"checks[{i}]"
        d = _object(c, f, {"name", "passed", "margin", "unit", "exact", "detail"})
        name, passed = _typed(d["name"], f"{f}.name", str), _typed(d["passed"], f"{f}.passed", bool)
        margin = d["margin"]
        if isinstance(margin, bool) or not isinstance(margin, (int, float, str)) or (
                isinstance(margin, str) and margin not in ("inf", "-inf", "nan")):
            raise InvalidArgument(f"{f}.margin", f"must be a number or 'inf' / '-inf' / 'nan', got {_show(margin)}")
        _typed(d["unit"], f"{f}.unit", str)
        _typed(d["exact"], f"{f}.exact", bool)
        _typed(d["detail"], f"{f}.detail", str)
        out.append((name, passed))
    return out


# ----------------------------------------------------------------------------- verification
@dataclass(frozen=True)
class VerificationResult:
    """Outcome of re-checking one certificate.

    ``consistent``: every recorded outcome is what the re-decision gives, and the recorded numbers
    agree with each other; ``valid``: consistent and the verdict is safe.  ``checks`` are the
    re-decided checks, ``problems`` every disagreement or failed check.
    """

    valid: bool
    consistent: bool
    kind: str
    checks: tuple[Check, ...]
    problems: tuple[str, ...]

    def __str__(self) -> str:
        if self.valid:
            return f"{self.kind}: valid ({len(self.checks)} checks re-decided)"
        return f"{self.kind}: INVALID\n" + "\n".join(f"  {p}" for p in self.problems)


def verify_certificate(cert: Any) -> VerificationResult:
    """Re-decide every check of a certificate from what it records (see the module docstring).

    Raises
    ------
    InvalidArgument
        The certificate is malformed; the message names the field.
    """
    top = {"format", "version", "kind", "ellipse", "footprint", "checks", "exact_checks", "verdict"}
    if not isinstance(cert, dict):
        raise InvalidArgument("certificate", f"must be a JSON object, got {type(cert).__name__}")
    kind = _one_of(cert.get("kind"), "kind", KINDS)
    extra = {"step": {"pose", "vertices", "obstacles"}, "transition": {"pose", "vertices", "next_ellipse"},
             "motion": {"motions", "geometries"}}[kind]
    _object(cert, "", top | extra)
    if cert["format"] != FORMAT:
        raise InvalidArgument("format", f"must be {FORMAT!r}, got {_show(cert['format'])}")
    if _typed(cert["version"], "version", int) != VERSION:
        raise InvalidArgument("version", f"must be {VERSION} (this library's format), got {cert['version']!r}")
    recorded = _recorded_checks(cert["checks"])
    exact_names = cert["exact_checks"]
    if not isinstance(exact_names, list) or not all(isinstance(n, str) for n in exact_names):
        raise InvalidArgument("exact_checks", f"must be a list of check names, got {_show(exact_names)}")
    verdict = _one_of(cert["verdict"], "verdict", ("safe", "unsafe"))
    try:
        fp = Footprint(_arr(cert["footprint"], "footprint", (None, 2)))
    except InvalidArgument as exc:
        raise InvalidArgument("footprint", str(exc).split(": ", 1)[-1]) from None
    ellipse = _ellipse(cert["ellipse"], "ellipse")
    problems: list[str] = []
    n = len(fp.vertices)
    if kind in ("step", "transition"):
        pose = _pose(cert["pose"], "pose")
        recorded_vertices = _arr(cert["vertices"], "vertices", (n, 2))
        verts = fp.at(pose)
        problems += _mismatch("vertices_match_pose", "recorded vertices", verts, recorded_vertices)
        if kind == "step":
            checks = step_checks(ellipse, verts, _arr(cert["obstacles"], "obstacles", (None, 2)))
        else:
            checks = transition_checks(ellipse, _ellipse(cert["next_ellipse"], "next_ellipse"), verts)
    else:
        raw_m, raw_g = cert["motions"], cert["geometries"]
        if not isinstance(raw_m, list) or not raw_m:
            raise InvalidArgument("motions", f"must be a non-empty list, got {_show(raw_m)}")
        if not isinstance(raw_g, list) or len(raw_g) != len(raw_m):
            raise InvalidArgument("geometries", f"must be a list of {len(raw_m)} geometries, got {_show(raw_g)}")
        motions = [_motion(m, f"motions[{i}]") for i, m in enumerate(raw_m)]
        geoms = [motion_geometry(fp, m) for m in motions]
        for i, (g, rec) in enumerate(zip(geoms, raw_g, strict=True)):
            problems += _geometry_mismatch(g, _geometry(rec, f"geometries[{i}]", n), i)
        checks = (continuity_check(motions), decide_geometry(ellipse, geoms))
    problems += _outcome_problems(checks, recorded, verdict, exact_names)
    consistent = not problems
    safe = all(c.passed for c in checks)
    problems += [f"{c.name} failed: margin {c.margin:+.6g} {c.unit}" + (f" ({c.detail})" if c.detail else "")
                 for c in checks if not c.passed]
    return VerificationResult(consistent and safe, consistent, kind, tuple(checks), tuple(problems))


def _outcome_problems(checks: tuple[Check, ...], recorded: list[tuple[str, bool]], verdict: str,
                      exact_names: list[str]) -> list[str]:
    """Every recorded outcome must be the re-decided one: the same checks in the same order, each with
    the same result, the verdict, and only names of those checks among the exact ones."""
    names = [c.name for c in checks]
    if [name for name, _ in recorded] != names:
        return [f"checks: recorded {[name for name, _ in recorded]}, but this kind has {names}"]
    out = [f"{c.name}: recorded as {'passed' if ok else 'failed'} but re-decided as "
           f"{'passed' if c.passed else 'failed'}" for c, (_, ok) in zip(checks, recorded, strict=True)
           if ok != c.passed]
    redecided = "safe" if all(c.passed for c in checks) else "unsafe"
    if verdict != redecided:
        out.append(f"verdict: recorded as {verdict!r}, re-decided as {redecided!r}")
    unknown = sorted(set(exact_names) - set(names))
    if unknown:
        out.append(f"exact_checks: {unknown} are not checks of this certificate")
    return out


def _mismatch(name: str, what: str, expected: np.ndarray, got: np.ndarray) -> list[str]:
    dev = float(np.max(np.abs(expected - got))) if expected.size else 0.0
    return [f"{name}: {what} are {dev:.3g} m from the ones recomputed"] if not dev <= POSE_ROUNDING_M else []


def _geometry_mismatch(expected: LineGeometry | ArcGeometry, got: LineGeometry | ArcGeometry, i: int) -> list[str]:
    """The recorded geometry must be the one recomputed from the recorded motion (decisions use the latter)."""
    if type(expected) is not type(got):
        return [f"geometries[{i}]: kind does not match motions[{i}]"]
    out = _mismatch(f"geometries[{i}]", "vertices", expected.vertices, got.vertices)
    if isinstance(got, LineGeometry):
        out += _mismatch(f"geometries[{i}]", "direction components", expected.direction, got.direction)
        same = got.length == expected.length
    else:
        out += _mismatch(f"geometries[{i}]", "centre coordinates", expected.centre, got.centre)
        same = (got.sense, got.pieces, got.half_tan) == (expected.sense, expected.pieces, expected.half_tan)
    if not same:
        out.append(f"geometries[{i}]: is not the checked geometry of motions[{i}]")
    return out


# ----------------------------------------------------------------------------- files
def read_json_documents(path: str | Path) -> list[Any]:
    """The JSON documents of a file: one JSON value, or JSON lines.  Every failure (missing file, a
    folder, not UTF-8, not JSON, nested too deeply, numbers too long) is an InvalidArgument naming the
    file and the line."""
    p = Path(path)
    try:
        text = p.read_bytes().decode("utf-8")
    except IsADirectoryError:
        raise InvalidArgument(str(p), "is a folder, not a file") from None
    except OSError as exc:
        raise InvalidArgument(str(p), f"cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise InvalidArgument(str(p), f"is not UTF-8 text (byte {exc.start})") from None
    parse: Callable[[str], Any] = json.loads
    try:
        return [parse(text)]
    except (ValueError, RecursionError):
        pass
    docs = []
    for k, line in enumerate(text.splitlines(), 1):
        if line.strip():
            try:
                docs.append(parse(line))
            except RecursionError:
                raise InvalidArgument(f"{p}: line {k}", "is nested too deeply") from None
            except ValueError as exc:
                raise InvalidArgument(f"{p}: line {k}", f"is not JSON ({str(exc)[:80]})") from None
    return docs


def iter_certificates(path: str | Path) -> Iterator[tuple[str, Any]]:
    """Yield (label, certificate) from a certificate JSON file, a JSON list, or a JSON-lines step log.

    In a step log each line is an object whose ``certificates`` field (a list) holds the certificates
    of that step.
    """
    docs = read_json_documents(path)
    for k, doc in enumerate(docs if not (len(docs) == 1 and isinstance(docs[0], list)) else docs[0]):
        if isinstance(doc, dict) and doc.get("format") != FORMAT and "certificates" in doc:
            inner = doc["certificates"]
            if not isinstance(inner, list):
                raise InvalidArgument(f"record {k}.certificates", f"must be a list, got {_show(inner)}")
            for j, c in enumerate(inner):
                yield f"record {k} certificate {j}", c
        else:
            yield f"certificate {k}", doc
