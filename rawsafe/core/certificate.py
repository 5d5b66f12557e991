"""JSON certificates of monitor verdicts, and their independent re-verification.

A certificate records every input of a verdict as exact values (the exact
decimal expansion of each double, e.g. "0.1000000000000000055511151231257827021181583404541015625"),
every check with its margin, and the verdict.  :func:`verify_certificate`
re-decides every check from the recorded inputs alone, with the same exact
predicates, and also checks that the recorded world vertices and motion
geometry agree with the recorded footprint and poses.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidArgument
from ..tolerances import POSE_CONSISTENCY_M
from .checks import Check, Verdict, step_checks, transition_checks
from .ellipse import Ellipse
from .footprint import Footprint, Pose
from .motion import ArcMotion, LineMotion, Motion, motion_to_dict
from .motion_check import ArcGeometry, LineGeometry, decide_geometry, motion_geometry

FORMAT = "rawsafe-certificate"
VERSION = 1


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
        out["motions"] = [_enc_motion(m) for m in inp["motions"]]
        out["geometries"] = [_enc_geometry(g) for g in inp["geometries"]]
    out["checks"] = [c.to_dict() for c in verdict.checks]
    out["exact_checks"] = list(verdict.exact_checks)
    out["verdict"] = "safe" if verdict.safe else "unsafe"
    return out


def _enc_motion(m: Motion) -> dict:
    d = motion_to_dict(m)
    return {k: _enc(v) for k, v in d.items()}


def _enc_geometry(g: LineGeometry | ArcGeometry) -> dict:
    if isinstance(g, LineGeometry):
        return {"kind": "line", "vertices": _enc(g.vertices), "direction": _enc(g.direction), "length": _enc(g.length)}
    return {"kind": "arc", "vertices": _enc(g.vertices), "centre": _enc(g.centre), "sense": g.sense,
            "pieces": g.pieces, "half_tan": _enc(g.half_tan)}


# ----------------------------------------------------------------------------- decoding
def _num(value: Any, field: str) -> float:
    """Decode one recorded number: a JSON number, or a decimal string that denotes a double exactly."""
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise InvalidArgument(field, f"must be a number or a decimal string, got {value!r}")
    if isinstance(value, float):  # a JSON number already denotes a double
        if not math.isfinite(value):
            raise InvalidArgument(field, f"must be finite, got {value!r}")
        return value
    try:
        dec = Decimal(str(value))
    except Exception:
        raise InvalidArgument(field, f"is not a decimal number: {value!r}") from None
    if not dec.is_finite():
        raise InvalidArgument(field, f"must be finite, got {value!r}")
    x = float(dec)
    if not math.isfinite(x) or Decimal(x) != dec:  # Decimal(float) is exact, so is the comparison
        raise InvalidArgument(field, f"{value!r} is not exactly a double")
    return x


def _arr(value: Any, field: str, shape: tuple[int | None, ...]) -> np.ndarray:
    if not isinstance(value, list):
        raise InvalidArgument(field, f"must be a list, got {type(value).__name__}")

    def walk(v: Any, path: str, depth: int) -> Any:
        if depth == len(shape):
            return _num(v, path)
        if not isinstance(v, list) or (shape[depth] is not None and len(v) != shape[depth]):
            raise InvalidArgument(path, f"must be a list of length {shape[depth] or 'n'}, got {v!r}"[:200])
        return [walk(x, f"{path}[{i}]", depth + 1) for i, x in enumerate(v)]

    arr = np.array(walk(value, field, 0), dtype=float)
    return arr.reshape((0,) + tuple(s or 0 for s in shape[1:])) if arr.size == 0 else arr


def _get(cert: dict, key: str) -> Any:
    if key not in cert:
        raise InvalidArgument(key, "is missing from the certificate")
    return cert[key]


def _ellipse(cert: dict, key: str) -> Ellipse:
    e = _get(cert, key)
    if not isinstance(e, dict):
        raise InvalidArgument(key, "must be an object with P, q, r")
    P = _arr(_get(e, "P"), f"{key}.P", (2, 2))
    q = _arr(_get(e, "q"), f"{key}.q", (2,))
    r = _num(_get(e, "r"), f"{key}.r")
    try:
        return Ellipse(P, q, r)
    except InvalidArgument as exc:
        raise InvalidArgument(f"{key}.{exc.field}", str(exc).split(": ", 1)[-1]) from None


def _motion(d: Any, i: int) -> Motion:
    f = f"motions[{i}]"
    if not isinstance(d, dict):
        raise InvalidArgument(f, "must be an object")
    start = _arr(_get(d, "start"), f"{f}.start", (3,))
    pose = Pose(*start)
    length = _num(_get(d, "length"), f"{f}.length")
    gear = _get(d, "gear")
    kind = _get(d, "kind")
    if kind == "line":
        return LineMotion(pose, length, gear)
    if kind == "arc":
        return ArcMotion(pose, length, gear, _get(d, "steer"), _num(_get(d, "turning_radius"), f"{f}.turning_radius"))
    raise InvalidArgument(f"{f}.kind", f"must be 'line' or 'arc', got {kind!r}")


def _geometry(d: Any, i: int, n: int) -> LineGeometry | ArcGeometry:
    f = f"geometries[{i}]"
    if not isinstance(d, dict):
        raise InvalidArgument(f, "must be an object")
    verts = _arr(_get(d, "vertices"), f"{f}.vertices", (n, 2))
    if d.get("kind") == "line":
        direction = _arr(_get(d, "direction"), f"{f}.direction", (2,))
        return LineGeometry(verts, direction, _num(_get(d, "length"), f"{f}.length"))
    if d.get("kind") == "arc":
        sense, pieces = _get(d, "sense"), _get(d, "pieces")
        if sense not in (1, -1) or not isinstance(pieces, int) or not 1 <= pieces <= 64:
            raise InvalidArgument(f, f"sense must be +-1 and pieces in 1..64, got {sense!r}, {pieces!r}")
        half = _num(_get(d, "half_tan"), f"{f}.half_tan")
        if not 0 <= half <= 1.0000000000000004:
            raise InvalidArgument(f"{f}.half_tan", f"must lie in [0, 1], got {half!r}")
        return ArcGeometry(verts, _arr(_get(d, "centre"), f"{f}.centre", (2,)), sense, pieces, half)
    raise InvalidArgument(f"{f}.kind", f"must be 'line' or 'arc', got {d.get('kind')!r}")


@dataclass(frozen=True)
class VerificationResult:
    """Outcome of re-checking one certificate: ``valid`` and the checks that failed (with margins)."""

    valid: bool
    kind: str
    checks: tuple[Check, ...]
    problems: tuple[str, ...]

    def __str__(self) -> str:
        if self.valid:
            return f"{self.kind}: valid ({len(self.checks)} checks re-decided)"
        return f"{self.kind}: INVALID\n" + "\n".join(f"  {p}" for p in self.problems)


def verify_certificate(cert: Any) -> VerificationResult:
    """Re-decide every check of a certificate from its recorded inputs alone.

    Raises
    ------
    InvalidArgument
        The certificate is malformed; the message names the field.
    """
    if not isinstance(cert, dict):
        raise InvalidArgument("certificate", f"must be a JSON object, got {type(cert).__name__}")
    if cert.get("format") != FORMAT:
        raise InvalidArgument("format", f"must be {FORMAT!r}, got {cert.get('format')!r}")
    kind = _get(cert, "kind")
    fp = Footprint(_arr(_get(cert, "footprint"), "footprint", (None, 2)))
    ellipse = _ellipse(cert, "ellipse")
    problems: list[str] = []
    n = len(fp.vertices)
    if kind in ("step", "transition"):
        pose = Pose(*_arr(_get(cert, "pose"), "pose", (3,)))
        verts = _arr(_get(cert, "vertices"), "vertices", (n, 2))
        dev = float(np.max(np.abs(verts - fp.at(pose))))
        if dev > POSE_CONSISTENCY_M:
            problems.append(f"vertices_match_pose: recorded vertices are {dev:.3g} m from footprint at pose")
        if kind == "step":
            obstacles = _arr(_get(cert, "obstacles"), "obstacles", (None, 2))
            checks = step_checks(ellipse, verts, obstacles)
        else:
            checks = transition_checks(ellipse, _ellipse(cert, "next_ellipse"), verts)
    elif kind == "motion":
        raw_m, raw_g = _get(cert, "motions"), _get(cert, "geometries")
        if not isinstance(raw_m, list) or not isinstance(raw_g, list) or len(raw_m) != len(raw_g) or not raw_m:
            raise InvalidArgument("geometries", "motions and geometries must be non-empty lists of equal length")
        motions = [_motion(m, i) for i, m in enumerate(raw_m)]
        geoms = [_geometry(g, i, n) for i, g in enumerate(raw_g)]
        for i, (m, g) in enumerate(zip(motions, geoms, strict=True)):
            problems += _geometry_mismatch(motion_geometry(fp, m), g, i)
        checks = (decide_geometry(ellipse, geoms),)
    else:
        raise InvalidArgument("kind", f"must be 'step', 'transition' or 'motion', got {kind!r}")
    recorded = {c.get("name"): c.get("passed") for c in cert.get("checks", []) if isinstance(c, dict)}
    for c in checks:
        if not c.passed:
            detail = f" ({c.detail})" if c.detail else ""
            problems.append(f"{c.name} failed: margin {c.margin:+.6g} {c.unit}{detail}")
        elif recorded.get(c.name) is False:
            problems.append(f"{c.name}: recorded as failed but re-decided as passed")
    if cert.get("verdict") != "safe":
        problems.append(f"verdict: recorded as {cert.get('verdict')!r}")
    return VerificationResult(not problems, kind, tuple(checks), tuple(problems))


def _geometry_mismatch(expected: LineGeometry | ArcGeometry, got: LineGeometry | ArcGeometry, i: int) -> list[str]:
    if type(expected) is not type(got):
        return [f"geometries[{i}]: kind does not match motions[{i}]"]
    dev = float(np.max(np.abs(expected.vertices - got.vertices)))
    if isinstance(got, LineGeometry):
        dev = max(dev, float(np.max(np.abs(expected.direction - got.direction))))
        covered = got.length >= expected.length
    else:
        dev = max(dev, float(np.max(np.abs(expected.centre - got.centre))))
        covered = got.sense == expected.sense and \
            got.pieces * math.atan(got.half_tan) >= expected.pieces * math.atan(expected.half_tan) * (1 - 1e-15)
    out = []
    if dev > POSE_CONSISTENCY_M:
        out.append(f"geometries[{i}]: deviates {dev:.3g} m from motions[{i}]")
    if not covered:
        out.append(f"geometries[{i}]: does not cover the whole of motions[{i}]")
    return out


def iter_certificates(path: str | Path) -> Iterator[tuple[str, Any]]:
    """Yield (label, certificate) from a certificate JSON file, a JSON list, or a JSON-lines step log.

    In a step log each line is an object whose ``certificates`` field (a list)
    or ``certificate`` field holds the certificates of that step.
    """
    text = Path(path).read_text()
    try:
        docs = [json.loads(text)]
    except json.JSONDecodeError:
        docs = []
        for k, line in enumerate(text.splitlines(), 1):
            if line.strip():
                try:
                    docs.append(json.loads(line))
                except json.JSONDecodeError as exc:
                    raise InvalidArgument(f"line {k}", f"is not JSON ({exc.msg})") from None
    for k, doc in enumerate(docs if not (len(docs) == 1 and isinstance(docs[0], list)) else docs[0]):
        if isinstance(doc, dict) and doc.get("format") != FORMAT and ("certificates" in doc or "certificate" in doc):
            inner = doc.get("certificates", [doc.get("certificate")])
            for j, c in enumerate(inner if isinstance(inner, list) else [inner]):
                yield f"record {k} certificate {j}", c
        else:
            yield f"certificate {k}", doc
