"""The ``rawsafe`` command line: run, filter, verify, bench, train, prove, reproduce."""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from ._extras import require
from .errors import InvalidArgument, MissingExtra
from .filter.api import DEFAULT_BACKEND, Backend
from .modes import CHOICES as MODE_CHOICES
from .modes import Mode
from .planning.config import PolicyKind

EXIT_OK, EXIT_VIOLATION, EXIT_MALFORMED = 0, 1, 2


def _cmd_filter(args: argparse.Namespace) -> int:
    from .core.certificate import certificate, exact_decimal
    from .errors import InfeasibleScene, SolverFailed
    from .filter import safety_filter
    from .io import default_scene_path, load_scene
    from .viz import plot_filter

    path = Path(args.scene) if args.scene else default_scene_path()
    scene, fov = load_scene(path)
    try:
        res = safety_filter(scene, backend=args.backend)
    except (InfeasibleScene, SolverFailed) as exc:
        print(f"rawsafe filter: STOP (fail safe): {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_VIOLATION
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    e, rep = res.ellipse, res.report
    result_doc = {
        "scene": str(path),
        "ellipse": {"P": e.P.tolist(), "q": e.q.tolist(), "r": e.r,
                    "exact": {"P": [[exact_decimal(v) for v in row] for row in e.P],
                              "q": [exact_decimal(v) for v in e.q], "r": exact_decimal(e.r)}},
        "centre": e.centre.tolist(), "semi_axes_m": e.semi_axes().tolist(), "R1": e.R1, "R2": e.R2,
        "metric_gap_m": e.metric_gap(), "nu": res.nu, "objective": res.objective,
        "lambda": res.lam.tolist(), "feasible": np.flatnonzero(res.feasible).tolist(),
        "solve": rep.to_dict(), "fov": fov.to_dict(),
    }
    (out / "filter_result.json").write_text(json.dumps(result_doc, indent=1))
    (out / "certificate.json").write_text(json.dumps(certificate(res.verdict), indent=1))
    png = plot_filter(scene, res, out / "filter.png")
    c, ax = e.centre, e.semi_axes()
    print(f"rawsafe filter: {path}")
    print(f"  scene    {len(scene.obstacles)} obstacle points, {len(scene.grid)} grid points, "
          f"goal ({scene.goal[0]:g}, {scene.goal[1]:g})")
    print(f"  solver   {rep.solver}: {rep.status}, {rep.iterations} iterations, {rep.seconds * 1e3:.0f} ms, "
          f"{len(rep.attempts)} attempt(s); program: {rep.program}")
    print(f"  ellipse  centre ({c[0]:.3f}, {c[1]:.3f}) m, semi-axes {ax[0]:.3f} x {ax[1]:.3f} m, "
          f"R1 {e.R1:.4f}, R2 {e.R2:.4f}, metric gap {e.metric_gap():.4f} m")
    print(f"  waypoints {res.n_feasible}/{len(scene.grid)} feasible (lambda < 1); nu = {res.nu:.4g}")
    v = res.verdict
    print(f"  monitor  {'SAFE' if v.safe else 'UNSAFE'}: " + ", ".join(f"{k.name} {k.margin:+.3g}" for k in v.checks)
          + (f"; exact path: {', '.join(v.exact_checks)}" if v.exact_checks else ""))
    print(f"  wrote    {out / 'filter_result.json'}, {out / 'certificate.json'}, {png}")
    return EXIT_OK if v.safe else EXIT_VIOLATION


def _cmd_verify(args: argparse.Namespace) -> int:
    from .core.certificate import iter_certificates, read_bytes, verify_certificate
    from .core.episode import split_lines
    from .core.strict_json import decode

    data = read_bytes(args.file)
    lines = split_lines(data)
    try:
        first = decode(lines[0].decode("utf-8"), "line 1") if lines else None
    except (InvalidArgument, UnicodeDecodeError):
        first = None                                  # not one record per line: a certificate file
    if isinstance(first, dict) and "record" in first:
        return _verify_episodes(args, data)
    if args.key:
        raise InvalidArgument("--key", f"{args.file} holds certificates, not an episode log: only logs are signed")
    worst = EXIT_OK
    count = 0
    for label, cert in iter_certificates(args.file):
        try:
            res = verify_certificate(cert)
        except InvalidArgument as exc:
            raise InvalidArgument(f"{args.file}: {label}: {exc.field}", str(exc).split(": ", 1)[-1]) from None
        except (TypeError, ValueError, KeyError, IndexError, RecursionError, OverflowError) as exc:
            # the schema should have refused it first: report, never a traceback
            raise InvalidArgument(f"{args.file}: {label}", f"malformed ({type(exc).__name__}: {exc})") from None
        count += 1
        if not res.valid:
            worst = EXIT_VIOLATION
            print(f"{label}: {res}")
    if count == 0:
        print(f"{args.file}: no certificate found", file=sys.stderr)
        return EXIT_MALFORMED
    print(f"rawsafe verify: {count} certificate(s), " + ("all valid (the paper's per-step conditions: they "
                                                         "certify safety only if every obstacle inside each "
                                                         "ellipse was sensed)" if worst == EXIT_OK
                                                         else "VIOLATION found"))
    if "sound" in args.require:
        print("rawsafe verify: --require sound: certificates never certify the sound argument; that takes an "
              "episode log (rawsafe-episode, with its header)")
        return EXIT_VIOLATION
    if "signed" in args.require:
        print("rawsafe verify: --require signed: certificates are never signed; that takes a signed episode log")
        return EXIT_VIOLATION
    return worst


def _verify_episodes(args: argparse.Namespace, data: bytes) -> int:
    """Each episode of a log (a header starts one) verified as a whole; exit 0 when every one is certified
    (or conditional, unless --require sound), 1 otherwise (also for a bad or missing signature with --key)."""
    from .core.episode import verify_log

    check, key_id = None, None
    if args.key:
        from .signing import signature_check

        check, key_id = signature_check(args.key)
    try:
        verdicts = verify_log(data, signature_check=check, key_id=key_id)
    except InvalidArgument as exc:
        raise InvalidArgument(f"{args.file}: {exc.field}", str(exc).split(": ", 1)[-1]) from None
    worst = EXIT_OK
    for n, v in enumerate(verdicts):
        print(f"{args.file}: episode {n}: {v}")
        if v.verdict in ("violated", "uncertified") or ("sound" in args.require and v.verdict != "certified"):
            worst = EXIT_VIOLATION
        if "signed" in args.require and not (v.signed_by is not None and v.signatures_checked):
            print(f"{args.file}: episode {n}: --require signed: "
                  + ("unsigned" if v.signed_by is None else "its signatures were not checked (give --key)"))
            worst = EXIT_VIOLATION
    return worst


def _cmd_keygen(args: argparse.Namespace) -> int:
    from .signing import Signer, generate_key_pair

    private, public = generate_key_pair(args.out)
    print(f"rawsafe keygen: key {Signer.from_file(private).key_id}")
    print(f"  private  {private} (keep it secret: it signs logs; rawsafe run --sign {private})")
    print(f"  public   {public} (give it to whoever verifies: rawsafe verify LOG --key {public})")
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from .experiments import bench

    if args.sweep:
        from .experiments.sweep import sweep

        print(sweep(repeats=args.repeats if args.repeats != 10 else 3, out=Path(args.out) / "sweep.png"))
        return EXIT_OK
    repeats = 3 if args.quick else args.repeats
    if args.maps:
        from .experiments.map_bench import bench_maps

        for m in args.maps:
            if not Path(m).is_file():
                raise InvalidArgument("--maps", f"{m} is not a file (a ROS map .yaml or a Gazebo world)")
        if args.maps_only:
            print(bench_maps(*args.maps, seed=args.seed))
            return EXIT_OK
    print(bench.run(repeats=repeats, monitor_repeats=20 if args.quick else 200, seed=args.seed,
                    maps=tuple(args.maps) if args.maps else None))
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .io import default_scenario_path, is_suite_file, load_scenario, load_suite
    from .io.scenario import with_params
    from .planning import PlannerConfig, run_episode
    from .viz import plot_episode

    path = Path(args.scenario) if args.scenario else default_scenario_path()
    if args.world:
        sc, path = _world_scenario(args), Path(args.world)
    elif args.pair is not None or is_suite_file(path):
        sc = load_suite(path).scenario(0 if args.pair is None else args.pair)
    else:
        sc = load_scenario(path)
    if args.bounds is not None and not args.world:
        raise InvalidArgument("--bounds", "goes with --world (a scenario file states its world's bounds)")
    mode = args.mode or sc.params.get("mode") or "sound"
    lacks = _world_import(sc.imported, path, mode, args.allow_missing, lambda t: print(t, file=sys.stderr)) \
        if sc.imported is not None else []
    try:
        sc = with_params(sc, footprint=args.footprint, robot_radius=args.robot_radius,
                         turning_radius=args.turning_radius, kinematics=args.kinematics, lidar=_lidar_param(args),
                         min_width=args.min_width, bounds=_bounds_param(args, sc.params.get("bounds")),
                         known_free_cell=args.known_cell)
    except InvalidArgument as exc:
        raise InvalidArgument(f"{path}: {exc.field}", str(exc).split(": ", 1)[-1]) from None
    weights = None
    if args.weights:   # the paper's agent with trained weights
        from .planning.policy import LinearPolicy

        weights = LinearPolicy.from_file(args.weights)
        if args.policy not in (None, PolicyKind.PAPER.value):
            raise InvalidArgument("--weights", "are the paper agent's: use them with --policy paper (or alone)")
        args.policy = PolicyKind.PAPER.value
    try:
        cfg = PlannerConfig.from_scenario(sc, args.mode, args.policy)
        if args.ignore_sensor_assumption:
            cfg = replace(cfg, check_sensor_assumption=False)
    except InvalidArgument as exc:
        raise InvalidArgument(f"{path}: {exc.field}", str(exc).split(": ", 1)[-1]) from None
    signer = None
    if args.sign:
        from .signing import Signer

        signer = Signer.from_file(args.sign)
    error = None
    if args.simulate_error:
        from .planning.simulated_error import SimulatedError

        error = SimulatedError.parse(args.simulate_error)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log_path = out / "steps.jsonl"
    with log_path.open("wb") as log, tqdm(total=cfg.max_steps, desc=f"{cfg.mode} {sc.name}"[:40], unit="step",
                                         leave=False, disable=args.quiet) as bar:
        def write(line: bytes) -> None:
            log.write(line + b"\n")
            log.flush()

        try:
            result = run_episode(sc.world, sc.start, sc.goal, cfg, on_step=lambda _: bar.update(), log=write,
                                 policy=weights, signer=signer, error=error, walkers=sc.walkers, world_lacks=lacks)
        except InvalidArgument as exc:   # the world or the start breaks what the mode assumes
            raise InvalidArgument(f"{path}: {exc.field}{_origin(exc.field, sc.imported)}",
                                  str(exc).split(": ", 1)[-1]) from None
    summary = {"scenario": str(path), "mode": str(cfg.mode), "policy": str(cfg.policy),
               "bounds": cfg.bounds.describe(), **({"simulated_error": error.describe()} if error else {}),
               "robot": {"footprint_m": cfg.footprint.vertices.tolist(), "kinematics": str(cfg.kinematics),
                         **({"turning_radius_m": cfg.turning_radius} if cfg.kinematics == "car" else {})},
               **({"weights": str(args.weights)} if args.weights else {}),
               **({"world_import": _import_summary(sc.imported, lacks)} if sc.imported is not None else {}),
               **result.summary()}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    png = plot_episode(sc.world, result, out / "trajectory.png", goal=sc.goal, fov=cfg.fov, footprint=cfg.footprint,
                       title=f"{cfg.mode.upper()} {sc.name}: {result.status}, {result.path_length:.1f} m")
    print(f"rawsafe run: {path} ({cfg.mode} mode, {cfg.policy} policy)")
    print(f"  robot    {_describe_robot(cfg)}")
    if cfg.mode == "sound":
        print(f"  bounds   {cfg.bounds.describe()}")
        print(f"  known    cells of {cfg.known_free_cell:g} m, obstacles at least "
              f"{cfg.sensor_assumption.min_width:g} m wide (the sensor assumption)")
    if error is not None:
        print(f"  errors   simulated: {error.describe()}")
    if sc.imported is not None and (sc.imported.heights or sc.imported.missing or lacks):
        print(f"  world    {_describe_import(sc.imported, lacks)}")
    print(f"  status   {result.status} ({result.reason}) after {len(result.steps)} steps, "
          f"{result.path_length:.2f} m driven")
    print(f"  timing   {summary['step_ms_mean']:.0f} +- {summary['step_ms_sd']:.0f} ms per step")
    print(f"  wrote    {log_path}, {out / 'summary.json'}, {png}")
    return EXIT_OK if result.status == "reached" else EXIT_VIOLATION


def _import_summary(report, lacks: list[str]) -> dict:
    from collections import Counter

    def reasons(items):
        return dict(Counter(item.rpartition(": ")[2] for item in items).most_common())

    h = report.heights
    heights = {} if h is None else {"heights_m": {"sensor": h.sensor, "ground_clearance": h.clearance,
                                                  "robot": h.robot}}
    return {**heights, "dropped": reasons(report.dropped),
            "missing": list(report.missing), "changed": list(report.notes), "assumed": list(report.assumed),
            "certificate_assumes_absent": lacks}


def _describe_import(report, lacks: list[str]) -> str:
    parts = [report.heights.describe()] if report.heights is not None else []
    parts += [f"{len(report.dropped)} dropped (not at the robot's heights)"] if report.dropped else []
    if report.missing:
        parts.append(f"{len(report.missing)} missing, allowed: the certificate assumes them absent" if lacks else
                     f"{len(report.missing)} missing (not in the world; no certificate rests on it)")
    return "; ".join(parts) or "everything imported"


def _bounds_param(args: argparse.Namespace, given: dict | None) -> dict | None:
    """The scenario's ``bounds`` parameter with --pose-error, --range-error, --tracking-error, --max-decel,
    --latency and --odometry-drift over it."""
    out = dict(given or {})
    if args.pose_error is not None:
        out["pose_m"], out["pose_deg"] = args.pose_error
    if args.range_error is not None:
        out["range_m"] = args.range_error
    if args.tracking_error is not None:
        out["tracking_m"] = args.tracking_error
    if args.max_decel is not None:
        out["decel"] = args.max_decel
    if args.latency is not None:
        out["latency"] = args.latency
    if args.odometry_drift is not None:
        out["odometry"] = list(args.odometry_drift)
    if args.obstacle_speed is not None:
        out["obstacle_speed"] = args.obstacle_speed
    return out or None


def _lidar_param(args: argparse.Namespace) -> dict | None:
    """The scenario's ``lidar`` parameter from --lidar, --lidar-offset and --trusted-range."""
    if args.lidar is None:
        if args.lidar_offset is not None or args.trusted_range is not None:
            from .filter.grid import FieldOfView

            fov, step = FieldOfView(), 0.5 * np.pi / 180          # the default sensor, as a lidar
            raise InvalidArgument("--lidar", "--lidar-offset and --trusted-range describe a lidar (--lidar); the "
                                  f"default sensor is --lidar {-fov.half_angle:.6g} {step:.6g} "
                                  f"{round(2 * fov.half_angle / step) + 1} 0 {fov.radius:g}")
        return None
    a_min, a_inc, count, r_min, r_max = args.lidar
    if count != int(count):
        raise InvalidArgument("--lidar", f"COUNT must be a whole number, got {count!r}")
    out = {"angle_min": a_min, "angle_increment": a_inc, "count": int(count), "range_min": r_min, "range_max": r_max}
    if args.lidar_offset is not None:
        out["offset"] = list(args.lidar_offset)
    if args.trusted_range is not None:
        out["trusted_range"] = args.trusted_range
    return out


def _describe_robot(cfg) -> str:
    """The body and kinematics an episode used, in one line."""
    from .core.footprint import Disc

    fp = cfg.footprint
    motion = "diff-drive (lines, turns on the spot)" if cfg.kinematics == "diff-drive" else \
        f"car (lines and arcs, turning radius {cfg.turning_radius:g} m)"
    lidar = cfg.lidar
    sensor = f"; lidar {len(lidar.ray_angles)} rays, range {lidar.range_max:g} m, trusted to " \
             f"{cfg.trusted_range:.3f} m, at {list(lidar.offset)}" if lidar is not None else ""
    if isinstance(fp, Disc):
        return f"disc of radius {fp.radius:.3f} m, {motion}{sensor}"
    return (f"{len(fp.vertices)}-gon footprint {np.round(fp.vertices, 4).tolist() if len(fp.vertices) <= 8 else ''}"
            f" (circumradius {fp.circumradius:.3f} m), {motion}{sensor}")


def _world_scenario(args: argparse.Namespace):
    """A scenario from --world FILE (Gazebo .sdf / .world, ROS map .yaml, rawsafe world .json), --start, --goal."""
    from .io import Heights, load_world_file, scenario_from_dict

    if args.scenario or args.start is None or args.goal is None:
        raise InvalidArgument("--world", "takes --start X Y DEG and --goal X Y instead of a scenario file")
    world_path = Path(args.world)
    given = {k: v for k, v in (("sensor", args.slice_height), ("clearance", args.ground_clearance),
                               ("robot", args.robot_height)) if v is not None}
    heights = Heights(**given) if given else None
    if heights is not None and world_path.suffix.lower() not in (".sdf", ".world"):
        raise InvalidArgument("--slice-height", f"(with --ground-clearance, --robot-height) cuts a Gazebo world (.sdf, "
                                                f".world); {world_path} is not one")
    world, report = load_world_file(world_path, bounds=args.bounds, unknown=args.unknown,
                                    model_path=args.model_path or None, min_width=args.min_width or 0.05,
                                    heights=heights)
    try:
        body = {k: v for k, v in (("footprint", args.footprint), ("robot_radius", args.robot_radius)) if v is not None}
        sc = scenario_from_dict({"name": world_path.stem, "world": world, "start": args.start, "goal": args.goal,
                                 "params": body})    # the start is checked for this body
    except InvalidArgument as exc:
        message = _where_in(str(exc).split(": ", 1)[-1], args.bounds is not None)
        raise InvalidArgument(f"{world_path}: {exc.field}", message) from None
    return replace(sc, imported=report)


def _origin(field: str, report) -> str:
    """" (from <where>)" for a field naming a world obstacle that a world file's import can place."""
    import re

    found = re.fullmatch(r"world\.obstacles\[(\d+)\]", field)
    if found is None or report is None or not report.origins:
        return ""
    return f" (from {report.origin(int(found.group(1)))})"


def _where_in(message: str, given: bool) -> str:
    """``message`` with the flag that sets the world's bounds when it is about them (and ``given`` is false)."""
    if "outside the world's bounds" not in message or given:
        return message
    return f"{message} (a Gazebo world's are its obstacles' extent grown by 5 m; rawsafe run --bounds X0 Y0 X1 Y1)"


def _world_import(report, path: Path, mode: str, allow_missing: bool, say) -> list[str]:
    """Say what a world file held besides its obstacles; refuse (sound mode) what is missing from it unless
    ``allow_missing``.  Returns what the certificate then assumes the world lacks (the log header's lines)."""
    from .io import skipped_summary

    for label, items in (("dropped", report.dropped), ("missing", report.missing), ("changed", report.notes),
                         ("assumed", report.assumed)):
        lines = skipped_summary(items)
        for line in lines[:6]:
            say(f"rawsafe run: {path}: {label} {line}")
        if len(lines) > 6:
            say(f"rawsafe run: {path}: {label} ... {len(lines) - 6} more kinds ({len(items)} in all; "
                        "summary.json lists them)")
    if report.missing and mode == "sound" and not allow_missing:
        first = skipped_summary(report.missing)[0]
        raise InvalidArgument(str(path), f"{len(report.missing)} thing(s) in it are not in the world as the robot "
                                         f"would meet them ({first}): a certificate would assume them absent; fix the "
                                         "file or the model path, or state it with rawsafe run --allow-missing")
    return report.lacks() if mode == "sound" else []


def _cmd_audit(args: argparse.Namespace) -> int:
    from .audit import audit_bag
    from .core.footprint import Footprint

    body = Footprint.from_nav2(args.footprint, args.robot_radius)
    report = audit_bag(args.bag, body, scan_topic=args.scan_topic, odom_topic=args.odom_topic,
                       no_return=args.no_return, start_free_radius=args.start_free_radius,
                       laser_offset=None if args.laser_offset is None else tuple(args.laser_offset))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "audit.json").write_text(json.dumps({**report.summary(), "steps": [vars(s) for s in report.steps]},
                                               indent=1))
    summary = report.summary()
    print(f"rawsafe audit: {args.bag}: {summary['certified_steps']}/{summary['steps']} odometry steps certified "
          f"by {summary['scans_used']} scans")
    for s in [s for s in report.steps if not s.certified][:5]:
        print(f"  uncertified {s.t0:.3f}-{s.t1:.3f} s from ({s.start[0]:.2f}, {s.start[1]:.2f}): {s.reason}")
    for item in report.contradictions[:5]:
        print(f"  CONTRADICTION {item}")
    for item in report.skipped[:5]:
        print(f"  skipped {item}")
    if report.skipped:
        print(f"  skipped  {len(report.skipped)} scans in all (audit.json lists them)")
    print(f"  wrote    {out / 'audit.json'}")
    return EXIT_OK if report.certified else EXIT_VIOLATION


def _cmd_reproduce(args: argparse.Namespace) -> int:
    import time

    from .experiments import reproduce
    from .experiments.suites import SUITES

    require("experiments")
    suites = SUITES if args.suite == "all" else (args.suite,)
    t0 = time.perf_counter()
    planners = reproduce.planner_set(args.modes, args.policy)
    if args.scheduler:
        require("distributed")
    store = reproduce.run(suites, args.out, workers=args.workers, planners=planners, scheduler=args.scheduler,
                          budget=reproduce.QUICK if args.quick else reproduce.Budget(), progress=not args.quiet)
    md = Path(args.out) / "results.md"
    print(md.read_text(), end="")
    print(f"rawsafe reproduce: {', '.join(suites)} in {time.perf_counter() - t0:.0f} s; results in {store}, "
          f"tables and figures in {args.out}/")
    return EXIT_OK


def _cmd_fuzz(args: argparse.Namespace) -> int:
    require("campaigns")
    if args.scheduler:
        require("distributed")
    from .testing.fuzz import Campaign, run_campaign

    c = Campaign(args.property, args.mode, args.examples, args.seed, args.out, args.chunk, args.max_steps)
    where = args.scheduler or f"{args.workers} local process(es)"
    print(f"rawsafe fuzz: {c.level}-level property, {c.mode} mode, {c.examples} examples on {where}")
    summary = run_campaign(c, workers=args.workers, scheduler=args.scheduler, progress=not args.quiet)
    print(summary.table())
    for name in summary.counterexamples:
        path = Path(c.out) / "counterexamples" / name
        if c.level == "faults":
            print(f"  python3 -c \"from rawsafe.testing.faults import replay; print(replay('{path}'))\"")
        else:
            print(f"  rawsafe {'filter' if c.level in ('filter', 'degenerate') else 'run'} {path}")
    return EXIT_VIOLATION if summary.failing_chunks else EXIT_OK


def _cmd_train(args: argparse.Namespace) -> int:
    from .planning.train import train

    policy = train(seed=args.seed)
    Path(args.out).write_text(policy.to_json())
    print(f"rawsafe train: seed {args.seed}, weights {policy.weights.round(3).tolist()} -> {args.out}")
    return EXIT_OK


def _proofs_package():
    """The sympy proofs: installed as rawsafe.proofs; in a source tree, the top-level proofs/ folder."""
    try:
        return importlib.import_module("rawsafe.proofs")
    except ModuleNotFoundError as missing:
        if missing.name != "rawsafe.proofs":
            raise
        return importlib.import_module("proofs")  # rawsafe imported from a clone (python3 -m rawsafe at its root)


def _cmd_prove(args: argparse.Namespace) -> int:
    require("proofs")
    proofs = _proofs_package()
    outcomes = proofs.run_all()
    print(proofs.format_table(outcomes))
    return EXIT_OK if all(o.ok for o in outcomes) else EXIT_VIOLATION


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="rawsafe", description="RAW safety filter and trusted runtime monitor.")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("filter", help="run the SDP safety filter on a local-frame scene file")
    p.add_argument("scene", nargs="?", help="scene JSON (default: the embedded wall-with-gap scene)")
    p.add_argument("--out", default="rawsafe-out", help="output folder (default: rawsafe-out)")
    p.add_argument("--backend", choices=[b.value for b in Backend], default=DEFAULT_BACKEND.value,
                   help=f"SDP back-end (default: {DEFAULT_BACKEND.value}; reference = cvxpy + Clarabel)")
    p.set_defaults(func=_cmd_filter)
    p = sub.add_parser("verify", help="verify an episode log as a whole, or re-check certificates")
    p.add_argument("file", help="an episode log (rawsafe run's steps.jsonl), a certificate, or a JSON list of them")
    p.add_argument("--require", action="append", choices=["sound", "signed"], default=[],
                   help="sound: exit 1 unless every episode is certified by the sound argument (not conditional); "
                        "signed: exit 1 unless every episode is signed and every signature was checked (--key); "
                        "give it once for each")
    p.add_argument("--key", default=None, help="public key (PEM): exit 1 unless the log is signed by it, unchanged "
                                               "(needs the sign extra)")
    p.set_defaults(func=_cmd_verify)
    p = sub.add_parser("keygen", help="make an Ed25519 key pair for signed episode logs (needs the sign extra)")
    p.add_argument("--out", required=True, help="folder for the two PEM files (created if missing)")
    p.set_defaults(func=_cmd_keygen)
    p = sub.add_parser("bench", help="time the filter and the monitor against baselines")
    p.add_argument("--repeats", type=int, default=10, help="scenes per size (default 10)")
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--quick", action="store_true", help="3 scenes per size")
    p.add_argument("--sweep", action="store_true", help="time against points (20..1e5) and grid size N; PNG")
    p.add_argument("--maps", nargs=2, metavar=("SMALL", "LARGE"), default=None,
                   help="time a TurtleBot3's steps on these two maps (ROS map .yaml or Gazebo world) instead of the "
                        "generated room-sized and building-sized floors")
    p.add_argument("--maps-only", action="store_true", help="with --maps: only the map table")
    p.add_argument("--out", default="rawsafe-out", help="folder for the sweep figure")
    p.set_defaults(func=_cmd_bench)
    p = sub.add_parser("run", help="run one RAW or AWGS episode on a scenario file")
    p.add_argument("scenario", nargs="?", help="scenario JSON/TOML (default: the embedded default world)")
    p.add_argument("--mode", choices=MODE_CHOICES, default=None,
                   help="planner: sound (known-free space), paper or raw (paper-faithful), awgs (no filter); "
                        "default: the scenario's, else sound")
    p.add_argument("--policy", choices=[k.value for k in PolicyKind], default=None,
                   help="waypoint choice: memory (cost-to-go over the map) or paper (the paper's linear-Q agent); "
                        "default: the scenario's, else memory")
    p.add_argument("--out", default="rawsafe-out", help="output folder (default: rawsafe-out)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--pair", type=int, default=None, help="start-goal pair of a suite file (default 0)")
    p.add_argument("--world", default=None, help="a world file instead of a scenario: Gazebo .sdf/.world, ROS map "
                                                 ".yaml, rawsafe .json (with --start and --goal)")
    p.add_argument("--start", type=float, nargs=3, metavar=("X", "Y", "DEG"), default=None)
    p.add_argument("--bounds", type=float, nargs=4, metavar=("X0", "Y0", "X1", "Y1"), default=None,
                   help="with --world: the world's walls (m; default: a Gazebo world's obstacles grown by 5 m)")
    p.add_argument("--model-path", action="append", default=[], metavar="DIR",
                   help="with a Gazebo --world: a folder <include> resolves model://NAME in (repeatable; default the "
                        "world's folder, its models folder and GAZEBO_MODEL_PATH)")
    p.add_argument("--footprint", default=None, help="the body as a Nav2 footprint string '[[x, y], ...]' (m, base "
                                                     "frame; default: the scenario's, else the 1 m square)")
    p.add_argument("--robot-radius", type=float, default=None, help="or a round body of this radius (m; the sound "
                                                                     "mode decides the disc exactly, the paper's "
                                                                     "ellipse checks its containing 16-gon)")
    p.add_argument("--kinematics", choices=["car", "diff-drive"], default=None,
                   help="car (Reeds-Shepp: lines and arcs) or diff-drive (lines and turns on the spot); default: "
                        "the scenario's, else car")
    p.add_argument("--turning-radius", type=float, default=None, help="a car's turning radius (m; default 1)")
    p.add_argument("--lidar", type=float, nargs=5, metavar=("ANGLE_MIN", "ANGLE_INCREMENT", "COUNT", "RANGE_MIN",
                                                            "RANGE_MAX"), default=None,
                   help="the lidar as its LaserScan states it (rad, m), e.g. a TurtleBot3's: 0 0.0174934 360 0.12 3.5")
    p.add_argument("--lidar-offset", type=float, nargs=3, metavar=("X", "Y", "YAW"), default=None,
                   help="the lidar's pose on the body (m, m, rad; default 0 0 0)")
    p.add_argument("--min-width", type=float, default=None,
                   help="the sensor assumption's width (m; default 0.05): obstacles are convex pieces at least this "
                        "wide, and rays this far apart at most within the trusted range; a grid map meets it with "
                        "its resolution")
    p.add_argument("--known-cell", type=float, default=None, metavar="M",
                   help="side of a known-free cell (m; default 0.1, or 0.05 for a body of circumradius under 0.5 m)")
    p.add_argument("--trusted-range", type=float, default=None,
                   help="how far the known-free map believes a scan (m; default: the largest range at which the "
                        "rays meet the sensor assumption)")
    p.add_argument("--pose-error", type=float, nargs=2, metavar=("E_P_M", "E_THETA_DEG"), default=None,
                   help="stated bound of the localisation error (m, deg): certificates hold for every pose within it, "
                        "and a step may re-localise within it")
    p.add_argument("--odometry-drift", type=float, nargs="+", default=None,
                   metavar="A_M B_PER_M C_DEG D_DEG_PER_M [TURN_RADIUS_M]",
                   help="certify against odometry drift instead of a map-frame pose error: between any two instants "
                        "the odometry's relative pose errs by at most A + B s (m) and C + D s (deg), s the odometer "
                        "travel between them (a turn of 1 rad counts as TURN_RADIUS_M, default 0.25 m); the "
                        "localiser (--pose-error) then only places the goal")
    p.add_argument("--range-error", type=float, default=None, metavar="M",
                   help="stated bound of each range's error (m)")
    p.add_argument("--max-decel", type=float, default=None, metavar="M_S2",
                   help="the deceleration the robot can always brake with (m/s^2): every certified motion leaves "
                        "its stopping motion in known-free space (default: an instant stop)")
    p.add_argument("--latency", type=float, default=None, metavar="S",
                   help="stated latency from a scan to its command taking effect (s; the planner's robot is at "
                        "rest while it plans, so only the log states it; the shield certifies the motion driven "
                        "meanwhile)")
    p.add_argument("--obstacle-speed", type=float, default=None, metavar="M_S",
                   help="sound mode: anything may move at up to this speed (people, robots; needs --max-decel): every "
                        "motion leaves the robot at rest before anything that fast can reach it (passive safety); "
                        "a scenario's walkers move through the world")
    p.add_argument("--tracking-error", type=float, default=None, metavar="M",
                   help="stated bound of the path-tracking error (m): the executed path within it of the commanded")
    p.add_argument("--simulate-error", default=None, metavar="SPEC",
                   help="the simulated robot errs: 'drift=A,B,C_DEG,D_DEG_PER_M pose=E_P,E_THETA_DEG range=M "
                        "tracking=M seed=K [worst]' (its scans and collisions at its true pose; the planner and the "
                        "log see the odometry's pose under --odometry-drift, else the localiser's)")
    p.add_argument("--goal", type=float, nargs=2, metavar=("X", "Y"), default=None)
    p.add_argument("--unknown", choices=["occupied", "free"], default="occupied",
                   help="ROS map cells of unknown occupancy (default: occupied)")
    p.add_argument("--weights", default=None, help="the paper agent's weights (a rawsafe train output); implies "
                                                    "--policy paper")
    p.add_argument("--sign", default=None, metavar="PRIVATE_KEY",
                   help="sign the episode log with this Ed25519 private key (rawsafe keygen; needs the sign extra)")
    p.add_argument("--slice-height", type=float, default=None, metavar="M",
                   help="with a Gazebo --world: the lidar's height above the floor, where the world is cut into the "
                        "robot's plane (m; default 0.2)")
    p.add_argument("--ground-clearance", type=float, default=None, metavar="M",
                   help="with a Gazebo --world: geometry wholly below this is floor, e.g. a floor slab (m; default "
                        "0.05)")
    p.add_argument("--robot-height", type=float, default=None, metavar="M",
                   help="with a Gazebo --world: geometry wholly above this is ceiling (m; default: the slice height)")
    p.add_argument("--allow-missing", action="store_true",
                   help="sound mode: run in a world file some of whose models are not imported (an include that "
                        "does not resolve, a mesh that cannot be read, ...); the log, the summary and the verdict "
                        "state that the certificate assumes them absent")
    p.add_argument("--ignore-sensor-assumption", action="store_true",
                   help="sound mode: drive in a world whose obstacles break the sensor assumption S (no guarantee)")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("reproduce", help="the paper's experiments (4 worlds, RRT, optimum bounds, AWGS); resumable")
    p.add_argument("suite", nargs="?", default="all", choices=["convex", "arbitrary", "corridors", "circles", "all"])
    p.add_argument("--out", default="rawsafe-reproduce", help="output folder (default: rawsafe-reproduce)")
    p.add_argument("--workers", type=int, default=2, help="parallel processes (default 2)")
    p.add_argument("--quick", action="store_true", help="pair 0 of each world, 2 short RRT runs (minutes)")
    p.add_argument("--modes", default="sound,paper,awgs", help="comma-separated planner modes (default: all three)")
    p.add_argument("--policy", choices=[k.value for k in PolicyKind], default=PolicyKind.MEMORY.value,
                   help="waypoint choice (default memory; --modes paper,awgs --policy paper is the paper's set-up)")
    p.add_argument("--scheduler", default=None, help="address of a Dask distributed scheduler (tcp://host:port)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_reproduce)
    p = sub.add_parser("fuzz", help="hypothesis campaign of a named property; saves replayable counterexamples")
    p.add_argument("--property", choices=["filter", "degenerate", "step", "episode", "faults", "errors", "moving"],
                   default="episode",
                   help="degenerate: scenes with an obvious ellipse the structured solver must answer; faults: random "
                        "fault schedules of the sensor, filter and policy; errors: pose, range and tracking errors "
                        "within the stated typical bounds (5 cm / 1 deg, 3 cm, 2 cm), must never collide; moving: "
                        "shielded episodes among walkers, none faster than the stated 1.5 m/s may meet the robot "
                        "while it moves (default: episode)")
    p.add_argument("--mode", choices=MODE_CHOICES, default=Mode.SOUND.value,
                   help="planner mode (paper or raw = the paper-faithful RAW; default sound)")
    p.add_argument("--examples", type=int, default=100, help="examples in total (default 100)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=2, help="local processes (default 2)")
    p.add_argument("--scheduler", default=None, help="address of a Dask distributed scheduler (tcp://host:port)")
    p.add_argument("--chunk", type=int, default=5, help="examples per task (default 5)")
    p.add_argument("--max-steps", type=int, default=30, help="steps per episode (default 30)")
    p.add_argument("--out", default="rawsafe-fuzz", help="output folder (default: rawsafe-fuzz)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_fuzz)
    p = sub.add_parser("train", help="retrain the waypoint policy (fitted Q iteration in the training world)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="policy_weights.json")
    p.set_defaults(func=_cmd_train)
    p = sub.add_parser("audit", help="check a recorded ROS 2 bag: did each odometry step stay in space its scans "
                                     "showed free?")
    p.add_argument("bag", help="a ROS 2 bag folder (sensor_msgs/LaserScan and nav_msgs/Odometry)")
    p.add_argument("--footprint", default=None, help="Nav2 footprint string '[[x, y], ...]' (m)")
    p.add_argument("--robot-radius", type=float, default=None, help="or a radius (m)")
    p.add_argument("--scan-topic", default="/scan")
    p.add_argument("--odom-topic", default="/odom")
    p.add_argument("--no-return", choices=["free", "unknown"], default="unknown",
                   help="what +inf means (REP 117: free; default unknown, the cautious reading)")
    p.add_argument("--start-free-radius", type=float, default=None, help="free disc about the first pose (m)")
    p.add_argument("--laser-offset", type=float, nargs=3, metavar=("X", "Y", "YAW"), default=None,
                   help="the laser's pose in the base frame (m, m, rad; default: the bag's /tf_static chain from "
                        "the odometry's child frame to the scans' frame, else 0 0 0)")
    p.add_argument("--out", default="rawsafe-audit")
    p.set_defaults(func=_cmd_audit)
    p = sub.add_parser("prove", help="run the sympy proofs of the safety argument and print the table")
    p.set_defaults(func=_cmd_prove)
    args = parser.parse_args(argv)
    return guarded(f"rawsafe {args.command}", lambda: args.func(args))


def guarded(program: str, run) -> int:
    """``run()``'s exit code; bad input (InvalidArgument, a missing extra) is one line on stderr naming
    ``program``, and exit 2 -- the CLI's commands and the examples end this way, never in a traceback."""
    try:
        return int(run())
    except InvalidArgument as exc:
        print(f"{program}: invalid input: {exc}", file=sys.stderr)
        return EXIT_MALFORMED
    except MissingExtra as exc:
        print(f"{program}: {exc}", file=sys.stderr)
        return EXIT_MALFORMED


if __name__ == "__main__":
    sys.exit(main())
