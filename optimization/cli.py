"""``rotorcosim optimize``: trapped-mode actuation and schedules, verified by co-simulation.

::

    rotorcosim optimize trapped-mode [SCENARIO] [--out DIR] [--actuators tdb|amb|both]
                                     [--workers N | --scheduler ADDRESS]
                                     [--robust [--robust-margin M] [--robust-phase-window DEG]]
    rotorcosim optimize schedule [SCENARIO] [--out DIR] [--horizon S] [--segments K]

``SCENARIO`` (default ``fig9``) provides the rotor, AMB and TDB data and the
actuation time; the optimized actuation is written into a copy of it
(``optimized.toml`` in ``--out``, default ``runs/<scenario>-trapped-mode`` or
``runs/<scenario>-schedule``), co-simulated, and everything is summarized in
``optimization.json`` / ``schedule.json`` (written atomically).

Exit status: 0 done (and, unless ``--no-verify``, the co-simulation recovered;
with ``--robust``: every variant recovered from the robust actuation); 1 it did
not recover; 2 invalid input, no converged optimum or an uncoverable variant.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

__all__ = ["add_optimize_parser", "main_optimize", "trapped_mode_report", "schedule_report",
           "Progress"]


def _finite(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        try:
            return _finite(v.item())
        except (TypeError, ValueError):
            return v
    return v


def _write_json(path: Path, data: dict) -> None:
    from ..cosim.results import atomic_write

    with atomic_write(path) as fh:
        json.dump(_finite(data), fh, indent=2, allow_nan=False)
        fh.write("\n")


def _actuation_dict(a) -> dict[str, float]:
    return {"tdb_whirl_amplitude_m": a.whirl_amplitude, "tdb_whirl_phase_rad": a.whirl_phase,
            "amb_counter_force_N": a.counter_force, "amb_counter_phase_rad": a.counter_phase}


class Progress:
    """One line per stage on stderr (``rotorcosim optimize: [3.2 s] stage``); silent if off.

    Example
    -------
    >>> Progress(enabled=False)("rub modes")
    """

    def __init__(self, *, enabled: bool = True, stream=None):
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()

    def __call__(self, line: str) -> None:
        if self.enabled:
            print(f"rotorcosim optimize: [{time.perf_counter() - self.t0:5.1f} s] {line}",
                  file=self.stream, flush=True)


def _quiet(_line: str) -> None:
    return None


def _rub_modes(ap) -> list[dict[str, Any]]:
    from .actuation import Actuation, assess_actuation
    from .rub_modes import VARIANTS, solve_rub_modes

    p = ap.problem
    modes = []
    for variant in VARIANTS:
        res = solve_rub_modes(p, variant=variant,
                              **({"contact": ap.contact} if variant == "refined" else {}))
        for m in res.modes:
            modes.append({"name": m.name, "variant": variant, "amb": "ideal",
                          "contact_force_N": m.contact_force_N, "phase_lag_deg": m.phase_lag_deg,
                          "whirl_radius_m": m.whirl_radius_m, "trapped": m.trapped})
    if ap.amb.model != "ideal":
        passive = assess_actuation(ap, Actuation(), bounce=False)
        for i, e in enumerate(passive.equilibria):
            modes.append({"name": f"C{i + 1}", "variant": "refined", "amb": ap.amb.model,
                          "contact_force_N": e.contact_force_N,
                          "phase_lag_deg": e.phase_lag_deg, "trapped": e.trapped})
    return modes


def _setup(scenario, progress, **kw):
    from .roles import ScenarioRoles, problem_from_scenario, scenario_roles

    roles = scenario if isinstance(scenario, ScenarioRoles) else scenario_roles(scenario)
    progress(f"roles: rotor {roles.rotor}, tdb {roles.tdb}, "
             + (f"amb {roles.amb}" if roles.amb else
                f"controller {roles.controller} ({roles.controller_source}) + actuator "
                f"{roles.actuator}") + f"; handles {list(roles.actuators)}")
    ap = problem_from_scenario(roles, progress=progress, **kw)
    return roles, ap


def _check_actuators(roles, actuators: str) -> None:
    from .roles import RoleError

    need = ("tdb", "amb") if actuators == "both" else (actuators,)
    missing = [a for a in need if a not in roles.actuators]
    if missing:
        raise RoleError(f"{roles.scenario.origin}: role 'actuators': --actuators {actuators} "
                        f"needs the handle(s) {missing}; the scenario has "
                        f"{list(roles.actuators)}")


def trapped_mode_report(scenario="fig9", *, actuators: str = "tdb",
                        amb_model: str = "describing-function", verify: bool = True,
                        out_dir: str | Path | None = None, limits=None,
                        progress=None, client=None, robust=None) -> dict[str, Any]:
    """Trapped modes of the scenario's system, least-effort actuation, co-simulated check.

    Returns the content of ``optimization.json``; with ``out_dir`` also writes
    ``optimized.toml`` there. ``progress``: a callable taking one line per stage.
    ``client``: a :class:`~.distributed.LocalPool` or a ``distributed.Client``
    whose workers solve the multi-start and run the verification
    (:mod:`.distributed`); ``None``: all here. The robust sweeps of a pool run
    on a local cluster of as many workers.
    ``robust``: :class:`~.robust_verify.RobustSettings` to add the robust
    actuation over the scenario's ``[optimization.uncertainty]`` variants and
    its co-simulated margins (``robustness``; ``robust.toml`` in ``out_dir``).

    Example
    -------
    >>> r = trapped_mode_report(verify=False)                           # doctest: +SKIP
    >>> r["actuation"]["tdb_whirl_amplitude_m"] < 1e-4                   # doctest: +SKIP
    True
    """
    from .actuation import optimize_actuation
    from .bounce_modes import find_bounce_orbits
    from .verify import actuation_scenario, verify_actuation, write_scenario

    t0 = time.perf_counter()
    say = progress or _quiet
    roles, ap = _setup(scenario, say, amb_model=amb_model, limits=limits)
    _check_actuators(roles, actuators)
    scn = roles.scenario
    p = ap.problem
    say("rub modes (eq 52 with the mount and the rigid closure, refined)")
    modes = _rub_modes(ap)
    say("bounce orbits (impulsive model)")
    bounce = find_bounce_orbits(p)
    bounce_modes = [{"name": o.name, "trapped": o.trapped,
                     "largest_multiplier": float(max(abs(o.multipliers))),
                     "phase_lag_deg": o.phase_lag_deg} for o in bounce.orbits]
    starts_map, run, where = _spread(client)
    say(f"least-effort actuation ({actuators}): IPOPT multi-start{where}")
    opt = optimize_actuation(ap, actuators=actuators, starts_map=starts_map)
    a = opt.assessment
    say(f"optimum: whirl {opt.actuation.whirl_amplitude:.4g} m at "
        f"{opt.actuation.whirl_phase:.4f} rad, counter-force {opt.actuation.counter_force:.4g} N"
        f" ({len(opt.starts)} solves, {opt.wall_time_s:.1f} s)")
    report: dict[str, Any] = {
        "command": "trapped-mode",
        "scenario": scn.name,
        "roles": roles.as_dict(),
        "formulation": {"variant": ap.variant, "amb_model": ap.amb.model,
                        "actuators": actuators,
                        "existence_margin": ap.limits.existence_margin,
                        "orbit_gap_margin_m": ap.limits.orbit_gap_margin,
                        "max_whirl_amplitude_m": ap.max_whirl_amplitude,
                        "max_counter_force_N": ap.max_counter_force},
        "rub_modes": modes,
        "bounce_modes": bounce_modes,
        "bounce_threshold_N": opt.bounce_threshold_N,
        "actuation": {**_actuation_dict(opt.actuation), "effort": opt.effort,
                      "predicted_recovery": a.recovers,
                      "min_tangential_deficit": a.min_tangential_deficit,
                      "orbit_A_gap_m": a.orbit_A_gap_m,
                      "amb_current_budget_N": a.amb_current_budget_N,
                      "surviving_rubs": [{"contact_force_N": e.contact_force_N,
                                          "phase_lag_deg": e.phase_lag_deg, "trapped": e.trapped}
                                         for e in a.equilibria]},
        "optimizer": {"solver": "ipopt", "wall_time_s": opt.wall_time_s,
                      "angles": len(opt.angles_rad),
                      "starts": [{"start": _actuation_dict(s.start),
                                  "return_status": s.return_status, "success": s.success,
                                  "iterations": s.iterations, "wall_time_s": s.wall_time_s,
                                  "effort": s.effort} for s in opt.starts]},
    }
    if ap.amb.identified is not None:
        report["identification"] = ap.amb.identified.as_dict()
    text = actuation_scenario(opt.actuation, roles)
    if out_dir is not None:
        write_scenario(Path(out_dir) / "optimized.toml", text)
    if verify:
        say(f"verification: co-simulating {scn.name} with the optimized actuation")
        v = verify_actuation(opt.actuation, roles, run=run)
        report["verification"] = {**v.as_dict(), "scenario_file": "optimized.toml"}
    if robust is not None:
        if client is not None and _is_pool(client):   # sweeps: a local cluster as big
            robust, client = replace(robust, sweep_workers=client.workers), None
        _robust(report, roles, actuators, robust, amb_model=amb_model, limits=limits,
                out_dir=out_dir, verify=verify, client=client, starts_map=starts_map, say=say)
    report["wall_time_s"] = time.perf_counter() - t0
    return report


def _is_pool(client) -> bool:
    """Whether ``client`` is a :class:`~.distributed.LocalPool` (not a Dask client)."""
    from .distributed import LocalPool

    return isinstance(client, LocalPool)


def _spread(client):
    """``(starts_map, run, where)`` of a :class:`~.distributed.LocalPool`, a client or None."""
    if client is None:
        return None, None, ""
    from .distributed import ClusterMap, ClusterRunner

    if _is_pool(client):
        return client, client.run, f" on {client.workers} local worker process(es)"
    return (ClusterMap(client), ClusterRunner(client),
            f" on {len(client.nthreads())} Dask worker(s)")


def _robust(report, roles, actuators, settings, *, out_dir, **kw) -> None:
    """``report["robustness"]`` and ``robust.toml`` (:func:`~.robust_verify.robust_section`)."""
    import tempfile

    from .robust_verify import robust_section
    from .verify import actuation_scenario, write_scenario

    with tempfile.TemporaryDirectory() as tmp:
        where = Path(out_dir) if out_dir is not None else Path(tmp)
        sec, a = robust_section(roles, actuators, settings, out_dir=where, **kw)
    if out_dir is not None:
        write_scenario(Path(out_dir) / "robust.toml",
                       actuation_scenario(a, roles, name=f"{roles.scenario.name}_robust"))
    report["robustness"] = sec


def schedule_report(scenario="fig9", *, options=None, verify: bool = True,
                    out_dir: str | Path | None = None, limits=None,
                    progress=None) -> dict[str, Any]:
    """Optimized actuation schedule (:func:`~.schedule.optimize_schedule`) and its co-simulation.

    Returns the content of ``schedule.json``; with ``out_dir`` also writes
    ``optimized.toml`` there.
    """
    from .schedule import ScheduleOptions, optimize_schedule
    from .verify import scenario_with_events, verify_events, write_scenario

    t0 = time.perf_counter()
    say = progress or _quiet
    opt = options if options is not None else ScheduleOptions()
    roles, ap = _setup(scenario, say, limits=limits)
    _check_actuators(roles, opt.actuators)
    scn = roles.scenario
    t_act = [ev.time for ev in scn.events if any(k.endswith("whirl_amplitude")
                                                 for k in ev.values)]
    decision = min(t_act) if t_act else 0.0
    say(f"schedule: multiple shooting over {opt.horizon} s from {decision} s "
        f"({opt.intervals} intervals, {opt.segments} segments)")
    r = optimize_schedule(ap, decision_time=decision, options=opt, progress=say)
    s = r.schedule
    report: dict[str, Any] = {
        "command": "schedule",
        "scenario": scn.name,
        "roles": roles.as_dict(),
        "formulation": {"model": "reduced rotating-frame model: rotor, TDB ring on its mount, "
                                 "actuated base with the hydraulic servo, Hertz contact with "
                                 "hysteresis and tanh friction, 8-pole AMB by its describing "
                                 "function", "method": "multiple shooting (RK4), IPOPT",
                        "horizon_s": opt.horizon, "intervals": opt.intervals,
                        "substeps": opt.substeps, "segments": opt.segments,
                        "actuators": opt.actuators, "effort_weight": opt.effort_weight,
                        "amb_fit_error": r.model_fit_error},
        "schedule": s.as_dict(),
        "prediction": {"contact_impulse_Ns": r.contact_impulse_Ns,
                       "passive_impulse_Ns": r.passive_impulse_Ns, "effort": r.effort,
                       "objective": r.objective,
                       "final_segment_recovers": r.final_assessment.recovers},
        "optimizer": {"solver": "ipopt", "wall_time_s": r.wall_time_s,
                      "starts": [{"name": st.name, "return_status": st.return_status,
                                  "success": st.success, "iterations": st.iterations,
                                  "wall_time_s": st.wall_time_s, "objective": st.objective}
                                 for st in r.starts]},
    }
    if ap.amb.identified is not None:
        report["identification"] = ap.amb.identified.as_dict()
    own = roles.amb if roles.amb else roles.controller
    text = scenario_with_events(roles, s.events(tdb=roles.tdb, amb=own,
                                                counter=roles.counter_prefix or "",
                                                step=scn.experiment.step),
                                description=f"{scn.description} -- optimized actuation "
                                            f"schedule from {decision} s")
    if out_dir is not None:
        write_scenario(Path(out_dir) / "optimized.toml", text)
    if verify:
        say(f"verification: co-simulating {scn.name} with the optimized schedule")
        v = verify_events(text, actuation_time=decision, base_dir=scn.base_dir,
                          horizon=opt.horizon)
        report["verification"] = {**v.as_dict(), "scenario_file": "optimized.toml"}
    report["wall_time_s"] = time.perf_counter() - t0
    return report


def add_optimize_parser(subparsers) -> Any:
    """Add ``optimize`` with its ``trapped-mode`` and ``schedule`` sub-commands.

    Example
    -------
    >>> import argparse
    >>> p = argparse.ArgumentParser(prog="rotorcosim")
    >>> _ = add_optimize_parser(p.add_subparsers(dest="command"))
    >>> p.parse_args(["optimize", "schedule", "--segments", "2"]).segments
    2
    """
    o = subparsers.add_parser(
        "optimize", help="optimize TDB/AMB actuation against trapped contact modes",
        description="Least-effort synchronous actuation (TDB whirl, AMB counter-force) that "
                    "leaves no trapped rub, or an actuation schedule from the trapped rub; "
                    "exported into the scenario and verified by co-simulation.")
    sub = o.add_subparsers(dest="optimize_command", metavar="PROBLEM")
    common = []
    t = sub.add_parser("trapped-mode", help="steady synchronous actuation (IPOPT, multi-start)",
                       description="Trapped rub and bounce modes of the scenario's system and "
                                   "the least-effort actuation that destabilizes them; writes "
                                   "optimization.json and optimized.toml.")
    t.add_argument("--actuators", choices=("tdb", "amb", "both"), default="tdb",
                   help="actuators to use (default: tdb, the paper's eq-53 whirl)")
    t.add_argument("--amb-model", choices=("ideal", "linear", "describing-function"),
                   default="describing-function", help="AMB model of the formulation")
    where = t.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="solve the starts and run the verification on N worker processes "
                            "of this machine (default: all in this process)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="... on the workers of this Dask scheduler (tcp://host:port); "
                            "they need rotorcosim installed, nothing else shared")
    _robust_arguments(t)
    common.append(t)
    s = sub.add_parser("schedule", help="actuation time schedule (multiple shooting)",
                       description="Start, ramp and segment amplitudes/phases after the "
                                   "scenario's actuation time, minimizing contact impulse plus "
                                   "effort; writes schedule.json and optimized.toml.")
    s.add_argument("--horizon", type=float, default=0.02, metavar="S",
                   help="optimized window after the actuation time (default 0.02 s)")
    s.add_argument("--segments", type=int, default=4, metavar="K",
                   help="piecewise-constant segments (default 4)")
    s.add_argument("--intervals", type=int, default=40, metavar="N",
                   help="shooting intervals (a multiple of K; default 40)")
    s.add_argument("--substeps", type=int, default=None, metavar="M",
                   help="RK4 steps per interval (default: steps of at most 2e-5 s)")
    s.add_argument("--actuators", choices=("tdb", "amb", "both"), default="tdb")
    s.add_argument("--effort-weight", type=float, default=0.5, metavar="W",
                   help="weight of the effort against the contact impulse (default 0.5)")
    common.append(s)
    for c in common:
        c.add_argument("scenario", nargs="?", default="fig9", metavar="SCENARIO",
                       help="scenario file or builtin name (default fig9)")
        c.add_argument("--out", metavar="DIR", default=None, help="output folder")
        c.add_argument("--no-verify", action="store_true",
                       help="skip the co-simulation of the optimized actuation")
        c.add_argument("--max-whirl-amplitude", type=float, default=None, metavar="M",
                       help="bound on the TDB whirl amplitude (m; default: the TDB's stroke)")
        c.add_argument("--quiet", action="store_true", help="no progress lines")
        c.set_defaults(func=main_optimize)
    o.set_defaults(func=main_optimize, optimize_parser=o)
    return o


def main_optimize(args) -> int:
    """Run ``rotorcosim optimize ...`` from parsed arguments (see the module docstring)."""
    from ..cosim.scenario import ScenarioError
    from ..cosim.loading import load_scenario
    from ..models.component import ComponentError

    cmd = getattr(args, "optimize_command", None)
    if cmd is None:
        parser = getattr(args, "optimize_parser", None)
        if parser is not None:
            parser.print_help()
        return 2
    say = Progress(enabled=not getattr(args, "quiet", False))
    try:
        scn = load_scenario(args.scenario)
        suffix = "trapped-mode" if cmd == "trapped-mode" else "schedule"
        out = Path(args.out) if args.out else Path("runs") / f"{scn.name}-{suffix}"
        verify = not args.no_verify
        limits = _limits(scn, args.max_whirl_amplitude)
        path = out / ("optimization.json" if cmd == "trapped-mode" else "schedule.json")
        if cmd == "trapped-mode":
            out.mkdir(parents=True, exist_ok=True)
            report = _trapped_mode(args, scn, verify=verify, out_dir=out, limits=limits,
                                   progress=say)
        else:
            from .schedule import ScheduleOptions

            sub = args.substeps or max(1, math.ceil(args.horizon / (args.intervals * 2e-5)
                                                    - 1e-9))
            opt = ScheduleOptions(horizon=args.horizon, segments=args.segments,
                                  intervals=args.intervals, substeps=sub,
                                  actuators=args.actuators, effort_weight=args.effort_weight)
            out.mkdir(parents=True, exist_ok=True)
            report = schedule_report(scn, options=opt, verify=verify, out_dir=out,
                                     limits=limits, progress=say)
    except (ScenarioError, ComponentError) as exc:
        msg = " ".join(str(exc).split())  # one line
        print(f"rotorcosim optimize: error: {msg}", file=sys.stderr)
        return 2
    _write_json(path, report)
    print(f"{scn.name}: {cmd} optimized in {report['optimizer']['wall_time_s']:.1f} s "
          f"({report['wall_time_s']:.1f} s in all); results in {out}")
    if "verification" in report:
        v = report["verification"]
        print(f"  co-simulation: recovered={v['recovered']} last contact {v['last_contact_s']} s")
    rob = report.get("robustness")
    if rob is not None:
        a = rob["actuation"]
        print(f"  robust: whirl {a['tdb_whirl_amplitude_m']:.4g} m at "
              f"{math.degrees(a['tdb_whirl_phase_rad']):.2f} deg, counter-force "
              f"{a['amb_counter_force_N']:.4g} N (robust.toml)")
        for m in rob.get("variants", []):
            w = m["phase_window_deg"]
            print(f"    {m['name']}: recovered={m['recovered']} amplitude margin "
                  f"{m['amplitude_margin']} phase window "
                  f"{'-' if w is None else f'{w[0]:.1f}..{w[1]:.1f} deg'}")
        if "all_recovered" in rob:
            print(f"  robust: all recovered={rob['all_recovered']} margins met="
                  f"{rob['margins_met']}")
            return 0 if rob["all_recovered"] else 1
        return 0
    if "verification" in report:
        return 0 if report["verification"]["recovered"] else 1
    return 0


def _robust_arguments(t) -> None:
    """``--robust`` and its settings on the ``trapped-mode`` parser."""
    g = t.add_argument_group("robust actuation over [optimization.uncertainty]")
    g.add_argument("--robust", action="store_true",
                   help="also find the least actuation that recovers in every variant of the "
                        "scenario's uncertainty set, and co-simulate its margins")
    g.add_argument("--robust-margin", type=float, default=1.2, metavar="M",
                   help="amplitude factor: each variant must also recover at 1/M of the "
                        "answer (default 1.2)")
    g.add_argument("--robust-phase-window", type=float, default=30.0, metavar="DEG",
                   help="each variant must also recover with the phase turned by DEG/2 "
                        "either way (default 30)")
    g.add_argument("--robust-amplitudes", default="0.6:1:9", metavar="SPEC",
                   help="verification grid: amplitude factors, START:STOP:N or v1,v2,... "
                        "(default 0.6:1:9; 1 is added)")
    g.add_argument("--robust-phases", default="-50:50:11", metavar="SPEC",
                   help="verification grid: phase offsets in degrees (default -50:50:11; 0 "
                        "is added)")


def _robust_settings(args):
    """:class:`~.robust_verify.RobustSettings` of the parsed ``--robust-*`` options."""
    from ..cosim.sweep.grid import SweepError, _parse_values
    from ..models.component import ComponentError
    from .robust import probes
    from .robust_verify import RobustSettings

    probes(args.robust_margin, args.robust_phase_window)   # checks both
    grid = {}
    for opt, spec in (("--robust-amplitudes", args.robust_amplitudes),
                      ("--robust-phases", args.robust_phases)):
        try:
            grid[opt] = _parse_values(opt, spec)
        except SweepError as exc:
            raise ComponentError(f"{opt} {spec}: {str(exc).split(': ', 1)[-1]}") from None
    if any(not f > 0 for f in grid["--robust-amplitudes"]):
        raise ComponentError(f"--robust-amplitudes {args.robust_amplitudes}: expected factors "
                             f"> 0, found {list(grid['--robust-amplitudes'])}")
    return RobustSettings(margin=args.robust_margin, phase_window_deg=args.robust_phase_window,
                          factors=grid["--robust-amplitudes"],
                          offsets_deg=grid["--robust-phases"])


def _trapped_mode(args, scn, **kw) -> dict[str, Any]:
    """``trapped_mode_report`` here, on a pool of ``--workers`` or with ``--scheduler``."""
    from ..models.component import ComponentError

    kw.update(actuators=args.actuators, amb_model=args.amb_model,
              robust=_robust_settings(args) if getattr(args, "robust", False) else None)
    workers, address = getattr(args, "workers", None), getattr(args, "scheduler", None)
    if workers is None and address is None:
        return trapped_mode_report(scn, **kw)
    if workers is not None:
        from .distributed import LocalPool

        with LocalPool(workers) as pool:
            return trapped_mode_report(scn, client=pool, **kw)
    from contextlib import ExitStack

    from ..cosim.sweep.ship import open_client

    stack = ExitStack()
    try:
        client, _local = stack.enter_context(open_client(address))
    except OSError as exc:
        raise ComponentError(f"--scheduler {address}: expected a reachable Dask scheduler, "
                             f"found none ({exc})") from None
    with stack:
        return trapped_mode_report(scn, client=client, **kw)


def _limits(scn, max_whirl: float | None):
    """ActuationLimits of the scenario's TDB and rotor, with an optional whirl bound."""
    if max_whirl is None:
        return None
    from .actuation_plant import ActuationLimits
    from .roles import RoleError, scenario_roles
    from .roles import _values as values

    if not (math.isfinite(max_whirl) and max_whirl > 0):
        raise RoleError(f"--max-whirl-amplitude: expected a finite value > 0 m, found "
                        f"{max_whirl}")
    roles = scenario_roles(scn)
    t, r = values(scn, roles.tdb), values(scn, roles.rotor)
    return ActuationLimits(stroke=max_whirl, actuator_force=t["actuator_force_limit"],
                           gravity=r["gravity"])
