"""Machine-checked (sympy) derivations of RAW's safety argument, tied to rawsafe's code.

Each module states one claim in words and symbols and has a ``check()`` that raises
:class:`ProofFailed` when sympy cannot establish it.  ``python -m proofs`` (or
``rawsafe prove``) prints the table; pytest collects every claim (tests/test_proofs.py).
Installed as ``rawsafe.proofs`` (extra ``proofs``: sympy).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from . import (
    arc_cover,
    congruence,
    disc_sweep,
    error_bounds,
    known_free,
    level_gap,
    metric_gap,
    motion_segments,
    occlusion,
    odometry_drift,
    overlap,
    passive_safety,
    positive_radius,
    row_operations,
    swept_region,
    vertex_sufficiency,
)
from ._core import Claim, ProofFailed

CLAIMS: tuple[Claim, ...] = tuple(m.CLAIM for m in (
    row_operations, congruence, level_gap, positive_radius, metric_gap, vertex_sufficiency, motion_segments,
    occlusion, overlap, known_free, arc_cover, swept_region, disc_sweep, error_bounds, odometry_drift,
    passive_safety))

__all__ = ["CLAIMS", "Claim", "Outcome", "ProofFailed", "run_all", "format_table"]


@dataclass(frozen=True)
class Outcome:
    claim: Claim
    ok: bool
    seconds: float
    message: str = ""

    @property
    def status(self) -> str:
        if not self.ok:
            return "FAILED"
        return "conditional" if self.claim.conditional_on else "proven"


def run_all() -> list[Outcome]:
    out = []
    for claim in CLAIMS:
        t0 = time.perf_counter()
        try:
            claim.check()
            out.append(Outcome(claim, True, time.perf_counter() - t0))
        except Exception as exc:  # a crash is a failed proof, reported, never a pass
            out.append(Outcome(claim, False, time.perf_counter() - t0, f"{type(exc).__name__}: {exc}"))
    return out


def format_table(outcomes: list[Outcome]) -> str:
    w = max(len(o.claim.name) for o in outcomes)
    lines = [f"{'claim':<{w}}  {'status':<11}  seconds", f"{'-' * w}  {'-' * 11}  -------"]
    for o in outcomes:
        lines.append(f"{o.claim.name:<{w}}  {o.status:<11}  {o.seconds:7.2f}")
        if not o.ok:
            lines.append(f"{'':<{w}}    {o.message[:300]}")
        elif o.claim.conditional_on:
            lines.append(f"{'':<{w}}    assumes: " + "; ".join(o.claim.conditional_on))
    total = sum(o.seconds for o in outcomes)
    failed = sum(not o.ok for o in outcomes)
    lines.append(f"{len(outcomes)} claims, {failed} failed, {total:.1f} s")
    return "\n".join(lines)
