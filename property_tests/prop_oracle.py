"""The trusted core against an independent exact oracle (property_tests/oracle.py), on adversarial inputs.

Strategies put a body vertex or an obstacle point within a few ulps of the levels -1 / 0 / 1, make P
equal I plus a rank-one term give or take ulps, scale coefficients into the subnormal range, tune the
maximum of f along a motion to 1e-15 of 0 on either side, drive arcs whose half-angle tangent is
near 1 (1 to 7 quarter turns) or along which a vertex stays exactly on f = 0, join motions with gaps,
mutate real certificates, and place an unknown cell so that the body's extreme point along a motion
reaches 3 nm to 1 cm into it (or stops short of it) for the sound mode's swept-region check.  Each
case returns a tally; the properties assert that no verdict is a false "safe", that point checks are
exact both ways, that safe_duration never exceeds the first crossing and stays within its tolerance of
it, that no unsafe or malformed certificate verifies, and that no motion (or clear_duration prefix)
passed as clear drives a body vertex into an unknown cell.

``python3 property_tests/oracle_campaign.py`` runs the same cases as a large campaign and prints the
counts (docs/site/trusted-core.md, "Rigorous arithmetic").
"""

from __future__ import annotations

import copy
import json
import math
from collections import Counter
from fractions import Fraction

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from rawsafe import (
    ArcMotion,
    Disc,
    Ellipse,
    Footprint,
    InvalidArgument,
    LineMotion,
    Pose,
    certificate,
    check_motion,
    check_step,
    check_transition,
    safe_duration,
    verify_certificate,
)
from rawsafe.core.motion import TurnMotion
from rawsafe.core.motion_check import CONTINUITY_M

try:
    from . import oracle
except ImportError:           # run as a script (the campaign)
    import oracle

# ----------------------------------------------------------------------------------------- strategies
_finite = {"allow_nan": False, "allow_infinity": False}
SCALES = (0, 0, 0, -20, -1000, -1060, -1070, 30)     # exponents: P, q scaled by 2^s before r is tuned
#: safe_duration must return a time within this (relative) of the first crossing
ACCURACY = 1e-6


def _ulps(x: float, k: int) -> float:
    for _ in range(abs(k)):
        x = math.nextafter(x, math.inf if k > 0 else -math.inf)
    return x


@st.composite
def matrices(draw) -> np.ndarray:
    """P >= I generic, I plus ulps, or I + v v^T with its off-diagonal nudged by ulps."""
    kind = draw(st.sampled_from(["generic", "identity", "rank_one"]))
    if kind == "generic":
        a, b, c = draw(st.floats(0, 2, **_finite)), draw(st.floats(-2, 2, **_finite)), draw(st.floats(0, 2, **_finite))
        L = np.array([[a, 0.0], [b, c]])
        P = L @ L.T + (1.0 + draw(st.floats(-0.3, 0.5, **_finite))) * np.eye(2)
    elif kind == "identity":
        P = np.array([[_ulps(1.0, draw(st.integers(-3, 3))), 0.0], [0.0, _ulps(1.0, draw(st.integers(-3, 3)))]])
        P[0, 1] = P[1, 0] = draw(st.sampled_from([0.0, 2.0**-52, -(2.0**-52), 2.0**-60]))
    else:
        v = np.array([draw(st.floats(-1, 1, **_finite)), draw(st.floats(-1, 1, **_finite))])
        P = np.eye(2) + np.outer(v, v)
        P[0, 1] = P[1, 0] = _ulps(float(P[0, 1]), draw(st.integers(-3, 3)))
    P[1, 0] = P[0, 1]
    return P


@st.composite
def ellipses_near(draw, targets: np.ndarray) -> Ellipse:
    """An ellipse whose f at one of ``targets`` is within a few ulps of -1, 0 or 1 (r tuned exactly, then
    walked by ulps), P and q possibly scaled by a power of 2 first (down to subnormals)."""
    M = draw(matrices())
    centre = np.array([draw(st.floats(-3, 3, **_finite)), draw(st.floats(-3, 3, **_finite))])
    s = 2.0 ** draw(st.sampled_from(SCALES))
    P, q = M * s, -2.0 * (M @ centre) * s
    P[1, 0] = P[0, 1]
    target = targets[draw(st.integers(0, len(targets) - 1))] if len(targets) else centre
    level = draw(st.sampled_from([-1.0, 0.0, 1.0]))
    base = oracle.f((oracle.fr(P[0, 0]), oracle.fr(P[0, 1]), oracle.fr(P[1, 1]), oracle.fr(q[0]), oracle.fr(q[1]),
                     Fraction(0)), oracle.fr(target[0]), oracle.fr(target[1]))
    r = _ulps(float(Fraction(level) - base), draw(st.integers(-4, 4)))
    try:
        return Ellipse(P, q, r)
    except InvalidArgument:
        assume(False)


@st.composite
def footprints_and_poses(draw) -> tuple[Footprint, Pose]:
    fp = draw(st.sampled_from([Footprint.square(1.0), Footprint.rectangle(1.4, 0.8, 0.3),
                               Footprint([[0.6, 0.0], [-0.3, 0.5], [-0.3, -0.5]]), Disc(0.45)]))
    far = draw(st.sampled_from([1.0, 1.0, 1e3, 9e3]))                # far from the world origin too
    pose = Pose(draw(st.floats(-1, 1, **_finite)) * far, draw(st.floats(-1, 1, **_finite)) * far,
                draw(st.floats(-math.pi, math.pi, **_finite)))
    return fp, pose


@st.composite
def step_cases(draw):
    fp, pose = draw(footprints_and_poses())
    verts = fp.at(pose)
    n = draw(st.integers(0, 40))
    rel = np.array([[draw(st.floats(-4, 4, **_finite)), draw(st.floats(-4, 4, **_finite))] for _ in range(n)])
    obstacles = np.unique(verts.mean(axis=0) + rel.reshape(-1, 2), axis=0)
    e = draw(ellipses_near(np.vstack([verts, obstacles])))
    return e, fp, pose, obstacles


@st.composite
def transition_cases(draw):
    fp, pose = draw(footprints_and_poses())
    verts = fp.at(pose)
    return draw(ellipses_near(verts)), draw(ellipses_near(verts)), fp, pose


@st.composite
def motions_at(draw, pose: Pose):
    """Lines, arcs (radius 1e-3 .. 5 m), arcs of 1-7 quarter turns give or take 1e-12, arcs of a full turn
    or more, turns on the spot (any angle, 1-7 quarter turns +- 1e-12, a full turn or more); either gear and
    steering."""
    gear, steer = draw(st.sampled_from([1, -1])), draw(st.sampled_from([1, -1]))
    kind = draw(st.sampled_from(["line", "arc", "quarters", "quarters", "turns", "spin"]))
    if kind == "line":
        return LineMotion(pose, draw(st.floats(0, 4, **_finite)), gear)
    if kind == "spin":
        angle = draw(st.one_of(st.floats(0, 3, **_finite),
                               st.integers(1, 7).map(lambda k: k * math.pi / 2 * (1 + 1e-12 * (k % 3 - 1))),
                               st.floats(2 * math.pi, 40, **_finite)))
        return TurnMotion(pose, angle, steer)
    radius = draw(st.one_of(st.sampled_from([1e-3, 1.0, 2.088606277895137]), st.floats(0.01, 5.0, **_finite)))
    if kind == "arc":
        length = draw(st.floats(0, 3, **_finite)) * radius
    elif kind == "quarters":
        length = radius * draw(st.integers(1, 7)) * math.pi / 2 * (1 + draw(st.floats(-1e-12, 1e-12, **_finite)))
    else:
        length = radius * 2 * math.pi * draw(st.floats(1, 20, **_finite))
    return ArcMotion(pose, min(length, 1e4), gear, steer, radius)


def _driven_max(e: Ellipse, fp: Footprint, m, samples: int = 400) -> float:
    return max(float(e(fp.at(m.pose_at(m.length * k / samples))).max()) for k in range(samples + 1))


@st.composite
def motion_cases(draw):
    """A motion, and an ellipse P >= I about it with the maximum of f along the motion tuned to 0 +- 1e-15
    (relative), or exactly 0 along an arc (a vertex on a circle about the turning centre)."""
    fp, pose = draw(footprints_and_poses())
    m = draw(motions_at(pose))
    if isinstance(m, (ArcMotion, TurnMotion)) and draw(st.booleans()):
        # f = |x - c|^2 - R^2 with c the turning centre: a vertex keeps its distance, f = its constant value
        c = m.centre
        far = float(np.max(np.sum((fp.at(pose) - c) ** 2, axis=1)))
        e = Ellipse(np.eye(2), -2.0 * c, float(c @ c) - far)
        return e, fp, m
    P = draw(matrices())
    centre = pose.position + np.array([draw(st.floats(-2, 2, **_finite)), draw(st.floats(-2, 2, **_finite))])
    e0 = Ellipse(P, -2.0 * P @ centre, float(centre @ P @ centre) - 25.0)
    peak = _driven_max(e0, fp, m)
    delta = draw(st.sampled_from([-1e-15, -1e-13, 0.0, 1e-13, 1e-15, -1e-9])) * (1 + abs(e0.r))
    try:
        return Ellipse(e0.P, e0.q, float(e0.r - peak + delta)), fp, m
    except InvalidArgument:
        assume(False)


@st.composite
def chain_cases(draw):
    """Two motions, the second starting a gap (0, sub-nanometre, about CONTINUITY_M, 1 mm) after the first."""
    fp, pose = draw(footprints_and_poses())
    a = draw(motions_at(pose))
    gap = draw(st.sampled_from([0.0, 1e-12, 0.5 * CONTINUITY_M, 2 * CONTINUITY_M, 1e-3]))
    end = a.end
    b = draw(motions_at(Pose(end.x + gap, end.y, end.theta)))
    e = Ellipse(np.eye(2), -2.0 * pose.position, float(pose.position @ pose.position) - 2500.0)
    return e, fp, [a, b], gap


@st.composite
def sweep_cases(draw):
    """A motion, and one unknown cell (0.1 m) placed so that the body's extreme point along the motion, in
    one of the four axis directions, reaches delta into it (delta < 0: stops that short of it)."""
    fp, pose = draw(footprints_and_poses())
    m = draw(motions_at(pose))
    assume(m.length <= 200.0)
    axis, sign = draw(st.sampled_from([0, 1])), draw(st.sampled_from([1, -1]))
    delta = draw(st.sampled_from([1e-2, 1e-4, 1e-6, 3e-9, 0.0, -1e-9, -1e-7, -1e-4, -1e-2]))
    return fp, m, axis, sign, delta, draw(st.floats(0.05, 0.95, **_finite))


# ----------------------------------------------------------------------------------------- the cases
def _compare(tally: Counter, checks, truth: dict[str, bool], flags: int) -> None:
    tally["point and matrix flags"] += flags
    for c in checks:
        if c.name not in truth:
            continue
        tally["checks"] += 1
        if c.passed and not truth[c.name]:
            tally["false safe"] += 1
        elif not c.passed and truth[c.name]:
            tally["false unsafe"] += 1


def run_step_case(case) -> Counter:
    e, fp, pose, obstacles = case
    tally = Counter()
    v = check_step(e, fp, pose, obstacles)
    truth = oracle.step_truth(e, v.inputs["vertices"], v.inputs["obstacles"])
    _compare(tally, v.checks, truth, 2 * len(fp.vertices) + len(obstacles) + 2)
    _certificate_cases(tally, v, lambda cert: _step_claim_holds(cert))
    return tally


def run_transition_case(case) -> Counter:
    e, e2, fp, pose = case
    tally = Counter()
    v = check_transition(e, e2, fp, pose)
    _compare(tally, v.checks, oracle.transition_truth(e, e2, v.inputs["vertices"]), 2 * len(fp.vertices))
    _certificate_cases(tally, v, lambda cert: _transition_claim_holds(cert))
    return tally


def run_motion_case(case) -> Counter:
    e, fp, m = case
    tally = Counter()
    v = check_motion(e, fp, [m])
    truth = oracle.motion_truth(e, fp, m)
    tally["motion checks"] += 1
    if isinstance(m, (ArcMotion, TurnMotion)):
        tally["arc covers checked"] += 1
        tally["arc cover short"] += not oracle.covers(v.inputs["geometries"][0], m.length, m.turning_radius)
    if truth is None:
        tally["oracle undecided"] += 1
    elif v.safe and not truth:
        tally["false safe"] += 1
    elif not v.safe and truth:
        tally["conservative (arc cover)" if isinstance(m, (ArcMotion, TurnMotion)) else "false unsafe"] += 1
    _certificate_cases(tally, v, lambda cert: _motion_claim_holds(cert))
    _safe_duration_case(tally, e, fp, m)
    return tally


def run_chain_case(case) -> Counter:
    e, fp, motions, gap = case
    tally = Counter()
    v = check_motion(e, fp, motions)
    tally["motion checks"] += 1
    a, b = motions
    actual = max(math.hypot(a.end.x - b.start.x, a.end.y - b.start.y),
                 abs(math.remainder(a.end.theta - b.start.theta, 2 * math.pi)))
    if v.check("motion_continuous").passed != (actual <= CONTINUITY_M):
        tally["continuity misjudged"] += 1
    _certificate_cases(tally, v, lambda cert: _motion_claim_holds(cert))
    return tally


#: a body vertex this deep (m) inside an unknown cell is a collision with unknown space: far above the
#: kinematics' float error at 9 km (~1e-11 m)
SWEEP_DEPTH_M = 1e-9


def run_sweep_case(case) -> Counter:
    from rawsafe.core.known_free import KnownFree

    fp, m, axis, sign, delta, along = case
    tally = Counter()
    cell = 0.1
    pts = np.vstack([oracle._body_at(fp.vertices, m, s) for s in np.linspace(0.0, m.length, 2001)])
    if isinstance(fp, Disc):            # the disc's extreme points along the axes: its centre's, plus its radius
        centres = np.vstack([oracle._body_at(np.zeros((1, 2)), m, s) for s in np.linspace(0.0, m.length, 2001)])
        pts = np.vstack([centres + fp.radius * np.array(d) for d in ((1, 0), (-1, 0), (0, 1), (0, -1))])
    extreme = pts[int(np.argmax(sign * pts[:, axis]))]
    lower = np.empty(2)
    lower[axis] = extreme[axis] - delta if sign > 0 else extreme[axis] + delta - cell
    lower[1 - axis] = extreme[1 - axis] - along * cell
    index = np.ceil((lower - pts.min(axis=0) + 1.5) / cell).astype(int)
    origin = lower - index * cell
    size = np.ceil((pts.max(axis=0) + 1.5 - origin) / cell) * cell
    known = KnownFree((origin[0], origin[1], origin[0] + size[0], origin[1] + size[1]), cell)
    known.known[:] = True
    known.known[index[0], index[1]] = False
    corner = [float(Fraction(float(known.origin[k])) + int(index[k]) * Fraction(cell)) for k in (0, 1)]
    depth = oracle.deepest_in_cell(fp, m, corner, cell)
    tally["swept-region checks"] += 1
    passed = known.motion_clear(fp, [m]).passed
    if passed and depth > SWEEP_DEPTH_M:
        tally["false safe"] += 1
        tally["false safe: swept region"] += 1
    elif not passed and delta <= -1e-2:
        tally["conservative (swept region, cell 1 cm away)"] += 1
    T, kept, check = known.clear_duration(fp, [m], t_max=m.length)
    tally["clear_duration calls"] += 1
    if check.passed and max(oracle.deepest_in_cell(fp, k, corner, cell) for k in kept) > SWEEP_DEPTH_M:
        tally["false safe"] += 1
        tally["false safe: clear_duration"] += 1
    return tally


def _safe_duration_case(tally: Counter, e: Ellipse, fp: Footprint, m) -> None:
    """T is never above the first crossing (the certified prefix is safe by the oracle) and, when it stops
    before t_max, the motion ACCURACY (relative) longer is unsafe by the oracle."""
    if float(e(fp.at(m.start)).max()) > 0:
        return
    t_max = m.length
    T, v = safe_duration(e, fp, [m], t_max=t_max)
    tally["safe_duration calls"] += 1
    kept = v.inputs["motions"]
    if T > 0 and not all(oracle.motion_truth(e, fp, k) is not False for k in kept):
        tally["safe_duration above the first crossing"] += 1
    longer = T * (1 + ACCURACY) + 1e-12
    if T < t_max and longer < t_max:
        beyond = [m.truncated(longer)]
        if all(oracle.motion_truth(e, fp, k) is True for k in beyond):
            tally["safe_duration short of the first crossing"] += 1
    # another speed and budget: T <= t_max and T * speed <= the certified length, on the exact rationals
    rng = np.random.default_rng(int(abs(m.length) * 1e6) % 2**32)
    speed = float(rng.choice([7.0, 0.3, 1.0 / 3.0, 5e-324, 1e-300, 1e4, float(10 ** rng.uniform(-8, 4))]))
    t_fast = float(rng.choice([t_max / speed if speed > 1e-300 else 1.0, rng.uniform(0, 10), 12.285714285714285]))
    t_fast = min(t_fast, 1e4)
    T, v = safe_duration(e, fp, [m], t_max=t_fast, speed=speed)
    tally["safe_duration calls"] += 1
    certified = sum((Fraction(k.length) for k in v.inputs["motions"]), Fraction(0))
    if T > t_fast or Fraction(T) * Fraction(speed) > certified or (T > 0 and not v.safe):
        tally["safe_duration past t_max or the certified length"] += 1


# ----------------------------------------------------------------------------------------- edges
_HUGE = (10**400, -(10**400), Fraction(10**400, 3), Fraction(1, 10**400) * 10**800, 2**1024)


@st.composite
def edge_cases(draw):
    """Numbers beyond the doubles (Python ints and Fractions) in every constructor and argument, semi-axes
    down to the smallest subnormal and up past what a coefficient holds (1e200 raised OverflowError once), and
    chains ending a hair past the domain's edge."""
    kind = draw(st.sampled_from(["huge", "axes", "edge"]))
    if kind == "huge":
        return kind, (draw(st.sampled_from(_HUGE)), draw(st.integers(0, 11)))
    if kind == "axes":
        tiny = st.sampled_from([5e-324, 1e-320, 1e-300, 1e-200, 1e-170, 1e-160, 1e-6])
        huge = st.sampled_from([1e6, 1.0000001e6, 1e10, 1e200, 1e300, 10**300])     # past sqrt(MAX_COEFFICIENT)
        first = draw(st.one_of(tiny, huge))
        return kind, (first, draw(st.one_of(tiny, st.floats(1e-3, 1e3), huge)), draw(st.floats(-4, 4)))
    over = draw(st.sampled_from([0.0, 1e-13, 2e-12, 1e-10, 5e-10, 2e-9]))
    return kind, (draw(st.sampled_from([1.0, -1.0])), draw(st.floats(0.1, 50.0)), over)


def run_edge_case(case) -> Counter:
    """Every such input gives an InvalidArgument or a well-formed answer, never another exception or a hang;
    continuity past the edge is judged on the real gap."""
    kind, args = case
    tally = Counter({"edge cases": 1})
    if kind == "huge":
        big, which = args
        e, sq = Ellipse(np.eye(2), [0.0, 0.0], -4.0), Footprint.square(1.0)
        makers = [lambda: Pose(big, 0.0, 0.0), lambda: Pose(0.0, 0.0, big),
                  lambda: Ellipse([[big, 0], [0, 1]], [0, 0], -1), lambda: Ellipse(np.eye(2), [big, 0], -1),
                  lambda: Footprint([[big, 0], [0, 1], [1, 1]]),
                  lambda: LineMotion(Pose(0, 0, 0), big), lambda: ArcMotion(Pose(0, 0, 0), 1.0, 1, 1, big),
                  lambda: Footprint.square(big), lambda: Ellipse.from_axes([0, 0], [big, 1.0]),
                  lambda: Footprint.circle(1.0, sides=big) if isinstance(big, int) else Footprint.circle(big),
                  lambda: safe_duration(e, sq, LineMotion(Pose(0, 0, 0), 1.0), t_max=big),
                  lambda: safe_duration(e, sq, LineMotion(Pose(0, 0, 0), 1.0), speed=big)]
        try:
            makers[which]()
            tally["untyped refusal"] += 1          # accepted a number beyond the doubles
        except InvalidArgument:
            tally["typed refusals"] += 1
        return tally
    if kind == "axes":
        a, b, angle = args
        try:
            el = Ellipse.from_axes([0.0, 0.0], [a, b], angle)
        except InvalidArgument:
            tally["typed refusals"] += 1
            return tally
        (p11, p12), (_, p22) = [[Fraction(float(v)) for v in row] for row in el.P]
        ok = p11 >= 1 and p22 >= 1 and (p11 - 1) * (p22 - 1) - p12 * p12 >= 0     # P - I >= 0, exactly
        tally["from_axes answers"] += 1
        tally["from_axes below I"] += not ok
        return tally
    sign, length, over = args
    start = Pose(sign * (1e4 - length), 0.0, 0.0 if sign > 0 else math.pi)
    a = LineMotion(start, length + over)
    x_end = Fraction(start.x) + Fraction(sign) * Fraction(a.length)        # exact for these lines (theta 0 or pi)
    b = LineMotion(Pose(sign * 1e4, 0.0, start.theta), 0.0)
    v = check_motion(Ellipse(np.eye(2), [-2e4 * sign, 0.0], 1e8 - 1e6), Footprint.square(1.0), [a, b])
    tally["motion checks"] += 1
    gap = abs(float(x_end - Fraction(sign * 1e4)))
    if gap > 1e-12 * 1e4 + CONTINUITY_M or gap < CONTINUITY_M - 1e-12 * 1e4:     # decidable within rounding
        tally["continuity misjudged"] += v.check("motion_continuous").passed != (gap <= CONTINUITY_M)
    return tally


# ----------------------------------------------------------------------------------------- certificates
def _roundtrip(cert):
    return json.loads(json.dumps(cert))


def _leaves(node, path=()):
    """Paths of every number (or decimal string) in a certificate."""
    if isinstance(node, dict):
        for k, v in node.items():
            if k not in ("checks", "exact_checks", "format", "kind", "verdict", "version"):
                yield from _leaves(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))
    elif isinstance(node, (str, int, float)) and not isinstance(node, bool):
        yield path


def _set(cert, path, value):
    node = cert
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


def _get(cert, path):
    for p in path:
        cert = cert[p]
    return cert


_JUNK = [None, True, "x", [], {}, [1, 2], "nan", 10**400, -0.0, "1e999"]


def _certificate_cases(tally: Counter, verdict, claim_holds, mutations: int = 4) -> None:
    """The honest certificate verifies exactly when the verdict is safe; mutated numbers or junk in any field
    either raise InvalidArgument or verify only when the oracle finds the mutated claim true."""
    cert = _roundtrip(certificate(verdict))
    res = verify_certificate(cert)
    tally["certificates verified"] += 1
    if res.valid != verdict.safe or not res.consistent:
        tally["honest certificate misjudged"] += 1
    paths = list(_leaves(cert))
    rng = np.random.default_rng(len(json.dumps(cert)) % 2**32)
    for k in range(mutations):
        bad = copy.deepcopy(cert)
        path = paths[int(rng.integers(len(paths)))]
        old = _get(bad, path)
        if k % 2 == 0:
            x = float(old) if not isinstance(old, str) else float(Fraction(old))
            step = int(rng.choice([-3, -1, 1, 3])) if rng.random() < 0.7 else None
            _set(bad, path, _ulps(x, step) if step is not None else x + float(rng.normal()) * 0.1)
        else:
            _set(bad, path, _JUNK[int(rng.integers(len(_JUNK)))])
        if k == mutations - 1:
            bad["checks"] = [dict(c, passed=not c["passed"]) for c in bad["checks"]]   # a flipped record too
        tally["mutated certificates"] += 1
        try:
            out = verify_certificate(bad)
        except InvalidArgument:
            tally["mutated: refused as malformed"] += 1
            continue
        if out.valid:
            if claim_holds(bad):
                tally["mutated: valid and true"] += 1
            else:
                tally["accepted unsafe certificate"] += 1
        else:
            tally["mutated: rejected"] += 1
    _inexact_literal_case(tally, cert, paths, rng)


def _inexact_literal_case(tally: Counter, cert: dict, paths: list, rng) -> None:
    """One number of the certificate's JSON text written as a literal that only rounds to its double (digits
    past the exact expansion, an underflowing or overflowing exponent): the strict reader must refuse it."""
    from rawsafe.core.strict_json import decode

    path = paths[int(rng.integers(len(paths)))]
    old = _get(cert, path)
    if not isinstance(old, str):
        return
    literal = str(rng.choice([old + ("" if "." in old or "E" in old else ".") + "0000000000000000000001",
                              old + "e-400" if "E" not in old else "1e-400", "1e400", "-0.1",
                              "8.9999999999999999999"]))
    from decimal import Decimal

    try:
        if math.isfinite(float(literal)) and Decimal(float(literal)) == Decimal(literal):
            return                                 # that literal is a double after all ("-0e-400")
    except ArithmeticError:
        pass                                       # an exponent beyond Decimal's range: no double
    marker = "\u0000MARK\u0000"
    bad = copy.deepcopy(cert)
    _set(bad, path, marker)
    text = json.dumps(bad).replace(json.dumps(marker), literal)
    tally["inexact literals"] += 1
    try:
        verify_certificate(decode(text, "certificate"))
    except InvalidArgument:
        tally["inexact literals: refused"] += 1
        return
    tally["accepted unsafe certificate"] += 1      # a literal that is no double decided as one
    tally["inexact literal accepted"] += 1


def _rebuilt(cert):
    e = Ellipse(np.array(cert["ellipse"]["P"], dtype=float), np.array(cert["ellipse"]["q"], dtype=float),
                float(cert["ellipse"]["r"]))
    return e, Footprint(np.array(cert["footprint"], dtype=float))


def _step_claim_holds(cert) -> bool:
    e, fp = _rebuilt(cert)
    pose = Pose(*(float(v) for v in cert["pose"]))
    return all(oracle.step_truth(e, fp.at(pose), np.array(cert["obstacles"], dtype=float).reshape(-1, 2)).values())


def _transition_claim_holds(cert) -> bool:
    e, fp = _rebuilt(cert)
    n = cert["next_ellipse"]
    e2 = Ellipse(np.array(n["P"], dtype=float), np.array(n["q"], dtype=float), float(n["r"]))
    return all(oracle.transition_truth(e, e2, fp.at(Pose(*(float(v) for v in cert["pose"])))).values())


def _motion_claim_holds(cert) -> bool:
    e, fp = _rebuilt(cert)
    motions = []
    for d in cert["motions"]:
        start = Pose(*(float(v) for v in d["start"]))
        motions.append(TurnMotion(start, float(d["angle"]), d["turn"]) if d["kind"] == "turn" else
                       LineMotion(start, float(d["length"]), d["gear"]) if d["kind"] == "line" else
                       ArcMotion(start, float(d["length"]), d["gear"], d["steer"], float(d["turning_radius"])))
    joined = all(max(math.hypot(a.end.x - b.start.x, a.end.y - b.start.y),
                     abs(math.remainder(a.end.theta - b.start.theta, 2 * math.pi))) <= CONTINUITY_M
                 for a, b in zip(motions, motions[1:], strict=False))
    return joined and all(oracle.motion_truth(e, fp, m) is True for m in motions)


# ----------------------------------------------------------------------------------------- the properties
def _no_violation(tally: Counter) -> None:
    for bad in ("false safe", "false unsafe", "accepted unsafe certificate", "honest certificate misjudged",
                "safe_duration above the first crossing", "safe_duration short of the first crossing",
                "continuity misjudged", "arc cover short", "safe_duration past t_max or the certified length",
                "inexact literal accepted", "untyped refusal", "from_axes below I"):
        assert tally[bad] == 0, (bad, dict(tally))


@given(edge_cases())
def test_edges_of_the_input_domain_are_refused_by_type_or_decided(case):
    _no_violation(run_edge_case(case))


@given(step_cases())
def test_step_checks_agree_with_the_oracle(case):
    _no_violation(run_step_case(case))


@given(transition_cases())
def test_transition_checks_agree_with_the_oracle(case):
    _no_violation(run_transition_case(case))


@given(motion_cases())
def test_motion_checks_and_safe_duration_agree_with_the_oracle(case):
    _no_violation(run_motion_case(case))


@given(chain_cases())
def test_continuity_is_decided_and_re_decided(case):
    _no_violation(run_chain_case(case))


@given(sweep_cases())
def test_no_passed_swept_region_reaches_into_an_unknown_cell(case):
    _no_violation(run_sweep_case(case))


def test_the_oracle_decides_the_driven_arc_up_to_its_exact_end():
    """Found by the campaign: a vertex reaches f = 0 exactly at the arc's end.  With tan's interval endpoint
    rounded to 15 digits the oracle checked 2e-16 beyond the end and called the monitor's (right) verdict a
    false safe; the endpoint is now taken exactly.  A longer arc must still be found unsafe."""
    h = float.fromhex
    e = Ellipse(P=[[1.0, h("0x0.0000000000001p-1022")], [h("0x0.0000000000001p-1022"), 1.0]],
                q=[h("-0x1.ce538cb15d8d4p+0"), h("-0x1.97eba4fbe5d0cp+1")], r=h("-0x1.42f7c6aacca00p+3"))
    fp = Footprint([[0.6, 0.0], [-0.3, 0.5], [-0.3, -0.5]])
    m = ArcMotion(Pose(h("-0x1.9f66c3a44edd4p-1"), h("-0x1.fe50e1f7bd10dp-577"), 0.0), h("0x1.72ad5cc2347f9p+2"),
                  1, 1, h("0x1.3f554fe849ea6p+2"))
    assert check_motion(e, fp, [m]).safe and oracle.motion_truth(e, fp, m) is True
    longer = ArcMotion(m.start, m.length * (1 + 1e-9), 1, 1, m.turning_radius)
    assert not check_motion(e, fp, [longer]).safe and oracle.motion_truth(e, fp, longer) is False
