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
decimal strings, or JSON numbers, whose decimal value is a double exactly (read as written:
:mod:`rawsafe.core.strict_json`); the file is one JSON text (a certificate or a list of them).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidArgument
from . import strict_json
from .checks import Check, Verdict, step_checks, transition_checks
from .ellipse import Ellipse
from .footprint import Footprint
from .motion import motion_to_dict
from .motion_check import (
    POSE_ROUNDING_M,
    ArcGeometry,
    LineGeometry,
    continuity_check,
    decide_geometry,
    motion_geometry,
)
from .schema import array, ellipse_field, json_object, motion_field, number, one_of, pose_field, show, typed
from .validate import as_points, require_type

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
    out["checks"] = [{**c.to_dict(), "margin": _enc_margin(c.margin)} for c in verdict.checks]
    out["exact_checks"] = list(verdict.exact_checks)
    out["verdict"] = "safe" if verdict.safe else "unsafe"
    return out


def _enc_margin(x: float) -> str:
    return exact_decimal(x) if math.isfinite(x) else repr(float(x))


def _enc_geometry(g: LineGeometry | ArcGeometry) -> dict:
    if isinstance(g, LineGeometry):
        return {"kind": "line", "vertices": _enc(g.vertices), "direction": _enc(g.direction), "length": _enc(g.length)}
    return {"kind": "arc", "vertices": _enc(g.vertices), "centre": _enc(g.centre), "sense": g.sense,
            "pieces": g.pieces, "half_tan": _enc(g.half_tan)}


# ----------------------------------------------------------------------------- the schema
def _geometry(value: Any, field: str, n: int) -> LineGeometry | ArcGeometry:
    kind = one_of(value.get("kind") if isinstance(value, dict) else None, f"{field}.kind", ("line", "arc"))
    if kind == "line":
        d = json_object(value, field, {"kind", "vertices", "direction", "length"})
        return LineGeometry(array(d["vertices"], f"{field}.vertices", (n, 2)),
                            array(d["direction"], f"{field}.direction", (2,)), number(d["length"], f"{field}.length"))
    d = json_object(value, field, {"kind", "vertices", "centre", "sense", "pieces", "half_tan"})
    pieces = typed(d["pieces"], f"{field}.pieces", int)
    if not 1 <= pieces <= MAX_PIECES:
        raise InvalidArgument(f"{field}.pieces", f"must lie in 1..{MAX_PIECES}, got {pieces}")
    return ArcGeometry(array(d["vertices"], f"{field}.vertices", (n, 2)),
                       array(d["centre"], f"{field}.centre", (2,)), one_of(d["sense"], f"{field}.sense", (1, -1)),
                       pieces, number(d["half_tan"], f"{field}.half_tan"))


def _recorded_checks(value: Any) -> list[tuple[str, bool]]:
    if not isinstance(value, list):
        raise InvalidArgument("checks", f"must be a list, got {show(value)}")
    out = []
    for i, c in enumerate(value):
        f = f"checks[{i}]"
        d = json_object(c, f, {"name", "passed", "margin", "unit", "exact", "detail"})
        name, passed = typed(d["name"], f"{f}.name", str), typed(d["passed"], f"{f}.passed", bool)
        if d["margin"] not in ("inf", "-inf", "nan"):       # recorded, never decided: but a number as written
            number(d["margin"], f"{f}.margin")
        typed(d["unit"], f"{f}.unit", str)
        typed(d["exact"], f"{f}.exact", bool)
        typed(d["detail"], f"{f}.detail", str)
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
    kind = one_of(cert.get("kind"), "kind", KINDS)
    extra = {"step": {"pose", "vertices", "obstacles"}, "transition": {"pose", "vertices", "next_ellipse"},
             "motion": {"motions", "geometries"}}[kind]
    json_object(cert, "", top | extra)
    if cert["format"] != FORMAT:
        raise InvalidArgument("format", f"must be {FORMAT!r}, got {show(cert['format'])}")
    if typed(cert["version"], "version", int) != VERSION:
        raise InvalidArgument("version", f"must be {VERSION} (this library's format), got {cert['version']!r}")
    recorded = _recorded_checks(cert["checks"])
    exact_names = cert["exact_checks"]
    if not isinstance(exact_names, list) or not all(isinstance(n, str) for n in exact_names):
        raise InvalidArgument("exact_checks", f"must be a list of check names, got {show(exact_names)}")
    verdict = one_of(cert["verdict"], "verdict", ("safe", "unsafe"))
    try:
        fp = Footprint(array(cert["footprint"], "footprint", (None, 2)))
    except InvalidArgument as exc:
        raise InvalidArgument("footprint", str(exc).split(": ", 1)[-1]) from None
    ellipse = ellipse_field(cert["ellipse"], "ellipse")
    problems: list[str] = []
    n = len(fp.vertices)
    if kind in ("step", "transition"):
        pose = pose_field(cert["pose"], "pose")
        recorded_vertices = array(cert["vertices"], "vertices", (n, 2))
        verts = fp.at(pose)
        problems += _mismatch("vertices_match_pose", "recorded vertices", verts, recorded_vertices)
        if kind == "step":
            # the scene constructor's domain: |coordinate| <= MAX_COORDINATE_M, no point twice
            obstacles = as_points(array(cert["obstacles"], "obstacles", (None, 2)), "obstacles")
            checks = step_checks(ellipse, verts, obstacles)
        else:
            checks = transition_checks(ellipse, ellipse_field(cert["next_ellipse"], "next_ellipse"), verts)
    else:
        raw_m, raw_g = cert["motions"], cert["geometries"]
        if not isinstance(raw_m, list) or not raw_m:
            raise InvalidArgument("motions", f"must be a non-empty list, got {show(raw_m)}")
        if not isinstance(raw_g, list) or len(raw_g) != len(raw_m):
            raise InvalidArgument("geometries", f"must be a list of {len(raw_m)} geometries, got {show(raw_g)}")
        motions = [motion_field(m, f"motions[{i}]") for i, m in enumerate(raw_m)]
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
    """The certificates of a file: one JSON value (a certificate or a list of them), read strictly
    (:mod:`rawsafe.core.strict_json`: numbers as written, no duplicate keys, no NaN).  Every failure (missing
    file, a folder, not UTF-8, not JSON) is an InvalidArgument naming the file and, for bytes that are not
    UTF-8, the byte.  A leading UTF-8 byte-order mark is allowed."""
    data = read_bytes(path)
    text = _utf8(data.removeprefix(BOM), str(path))
    doc = strict_json.decode(text, str(path))
    return doc if isinstance(doc, list) else [doc]


#: the UTF-8 byte-order mark some editors put first; it is not part of the document
BOM = b"\xef\xbb\xbf"


def read_bytes(path: str | Path) -> bytes:
    """A file's bytes; a missing file, a folder or an unreadable one is an InvalidArgument naming it."""
    p = Path(path)
    try:
        return p.read_bytes()
    except IsADirectoryError:
        raise InvalidArgument(str(p), "is a folder, not a file") from None
    except OSError as exc:
        raise InvalidArgument(str(p), f"cannot be read ({exc.strerror or exc})") from None


def _utf8(data: bytes, where: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidArgument(where, f"is not UTF-8 text (byte {exc.start}: {data[exc.start:exc.start + 1]!r})"
                              ) from None


def iter_certificates(path: str | Path) -> Iterator[tuple[str, Any]]:
    """Yield (label, certificate) from a certificate JSON file or a JSON list of certificates.  An episode
    record (an object with a ``record`` field) is refused: a log's records are verified only as a whole
    episode, from its header (``rawsafe verify`` reads such a file as an episode log)."""
    for k, doc in enumerate(read_json_documents(path)):
        if isinstance(doc, dict) and "record" in doc:
            raise InvalidArgument(f"{path}: document {k}", "is an episode record without its episode's header; "
                                                           "an episode log must start with its header")
        yield f"certificate {k}", doc
