r"""``rotorcosim stability``: thermal-bend stability of a scenario's rotor/seal over speed.

::

    rotorcosim stability [SCENARIO] [--speeds START:STOP:N] [--out DIR] [--no-plots] [-q]

``SCENARIO`` (a builtin scenario name or a ``.toml`` path; default
``thermal_spiral``) names the configuration: its rotor, rub and thermal
components are mapped onto the frequency-domain loop of paper eq 41–45
(:func:`loop_from_scenario`):

* rotor ``builtin:rotor_harmonic`` or ``builtin:rotor_fe_seal``:
  :class:`~rotorcosim.models.thermal.fe_rotor.FERotorBend` of
  :func:`~rotorcosim.models.thermal.harmonic.table1_seal_rotor` (build options
  ``cutoff``, ``static_correction``), station ``seal``;
* rub ``builtin:rub_mean`` or ``builtin:rub``:
  :class:`~rotorcosim.models.thermal.heat_input.FrictionElement` from ``mu,
  k_seal, theta0, half_arc, radius``, its contact from the static force
  ``preload + k_seal (delta_0 - clearance)`` (``delta_0``: gravity sag toward
  the element);
* thermal ``builtin:thermal_bend``: the ``[thermal]`` section of table1.toml;
  ``heat_partition`` and ``sinc(heat_arc)`` scale the heat input.

The default configuration is the Table 1 FE rotor on its linear AMB supports
with the stiff seal of ``thermal_spiral`` (threshold 842.9 rad/s in the
default range 100–1000 rad/s).

At each speed (:func:`~rotorcosim.optimization.thermal_stability.assess_stability`):
the Nyquist encirclements of ``+1``, the verdict, the maximum of the eq-44
bound and whether it is below 1, and the dominant closed-loop pole (growth
and spiral rate), plus ``quasi_static_ratio = |s| / min_k |i Omega - lambda_k|``
(rotor poles ``lambda_k``): the slow-time co-simulation of the scenario is
valid where it is small. Threshold speeds are refined with ``brentq`` on the
growth rate between speeds of opposite verdict.

Files in ``--out`` (default ``runs/<scenario>-stability``), each written
atomically: ``stability.json``, ``nyquist.png`` (loci next to each
threshold and at the ends of the range), ``sv_bound.png`` (eq 44 at the
speed nearest a threshold, else at the largest loop gain) and
``stability_map.png``. Bad input prints one error line, exits with status 2
and writes nothing.

Example
-------
>>> import argparse, tempfile
>>> from rotorcosim.studies.stability import add_stability_parser, main_stability
>>> sub = argparse.ArgumentParser().add_subparsers()
>>> p = add_stability_parser(sub)
>>> args = p.parse_args(["--speeds", "800:900:2", "--out", tempfile.mkdtemp(), "-q", "--no-plots"])
>>> main_stability(args)
thermal_spiral: 2 speeds, 1 unstable, thresholds 842.916 rad/s; results in ...
0
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

__all__ = ["StabilityInputError", "ScaledHeatSource", "LoopConfiguration", "parse_speeds",
           "loop_from_scenario", "stability_report", "add_stability_parser", "main_stability"]

_ROTORS = ("rotor_harmonic", "rotor_fe_seal")
_RUBS = ("rub_mean", "rub")
_THERMAL = ("thermal_bend",)


class StabilityInputError(ValueError):
    """Bad command-line input (speeds, scenario, configuration)."""


@dataclass(frozen=True)
class ScaledHeatSource:
    """A heat source whose coefficients ``(w_B, w_F)`` are scaled by ``factor``.

    The fraction ``heat_partition`` of the heat that enters the rotor and the
    arc factor of a heat input spread by the thermal component.

    Example
    -------
    >>> from rotorcosim.models.thermal.heat_input import FrictionElement
    >>> seal = FrictionElement(friction_coefficient=0.2, stiffness=1e5)
    >>> half = ScaledHeatSource(seal, 0.5).heat_moment_coefficients(1j, speed=1.0)[1]
    >>> bool(half == 0.5 * seal.heat_moment_coefficients(1j, speed=1.0)[1])
    True
    """

    source: Any
    factor: float

    def heat_moment_coefficients(self, s_fixed, *, speed: float):
        w_B, w_F = self.source.heat_moment_coefficients(s_fixed, speed=speed)
        return self.factor * w_B, self.factor * w_F


@dataclass(frozen=True)
class LoopConfiguration:
    """What :func:`loop_from_scenario` mapped, for the report."""

    rotor: str
    seal: dict
    section: dict
    heat_factor: float
    components: dict

    def as_dict(self) -> dict[str, Any]:
        return {"rotor": self.rotor, "seal": self.seal, "section": self.section,
                "heat_factor": self.heat_factor, "components": self.components,
                "bend_input": "complex"}


def parse_speeds(text: str) -> np.ndarray:
    """``"START:STOP:N"`` -> ``N`` evenly spaced speeds (rad/s), ``0 < START <= STOP``.

    Example
    -------
    >>> parse_speeds("100:1000:4").tolist()
    [100.0, 400.0, 700.0, 1000.0]
    """
    parts = str(text).split(":")
    if len(parts) != 3:
        raise StabilityInputError(f"--speeds: expected START:STOP:N, found {text!r}")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise StabilityInputError(f"--speeds: expected numbers START and STOP in rad/s, found "
                                  f"{text!r}") from None
    try:
        n = int(parts[2])
    except ValueError:
        raise StabilityInputError(f"--speeds: expected an integer N, found {parts[2]!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0 or hi < lo:
        raise StabilityInputError(f"--speeds: expected 0 < START <= STOP (rad/s), found "
                                  f"START = {parts[0]}, STOP = {parts[1]}")
    if n < 1 or (n == 1 and hi != lo) or (n > 1 and hi == lo):
        raise StabilityInputError(f"--speeds: expected N >= 2 for START < STOP (N = 1 for "
                                  f"START = STOP), found N = {n}")
    if n > 100000:
        raise StabilityInputError(f"--speeds: expected at most 100000 speeds, found {n}")
    return np.linspace(lo, hi, n)


def _find(scn, names: Sequence[str], what: str) -> str:
    found = [c for c, spec in scn.components.items() if spec.builtin in names]
    if len(found) != 1:
        kinds = ", ".join("builtin:" + n for n in names)
        raise StabilityInputError(
            f"{scn.origin}: expected one {what} component ({kinds}), "
            f"found {len(found)}{': ' + ', '.join(found) if found else ''}")
    return found[0]


def loop_from_scenario(scenario):
    """The :class:`~rotorcosim.models.thermal.loop.ThermalLoop` of a scenario (module doc).

    Returns
    -------
    (ThermalLoop, LoopConfiguration)

    Example
    -------
    >>> from rotorcosim.cosim.loading import load_scenario
    >>> loop, cfg = loop_from_scenario(load_scenario("thermal_spiral"))
    >>> loop.source.stiffness, cfg.seal["contact"]
    (4000000.0, 'intermittent')
    """
    from ..models.registry import split_build_options
    from ..models.thermal import harmonic
    from ..models.thermal.fe_rotor import FERotorBend
    from ..models.thermal.heat_input import FrictionElement
    from ..models.thermal.loop import ThermalLoop
    from ..models.thermal.realization import build_realization
    from ..models.thermal.section import ThermalSection
    from .components import scenario_component

    scn = scenario
    r_name = _find(scn, _ROTORS, "rotor")
    h_name = _find(scn, _RUBS, "rub")
    t_name = _find(scn, _THERMAL, "thermal")
    r_spec, h_spec, t_spec = (scn.components[n] for n in (r_name, h_name, t_name))

    def values(name):
        comp = scenario_component(scn, name)
        spec = scn.components[name]
        return comp, {q.name: float(spec.parameters.get(q.name, q.value))
                      for q in comp.parameters}

    _, r_opts = split_build_options(r_spec.build)
    red = harmonic.table1_seal_rotor(cutoff=r_opts.get("cutoff"),
                                     static_correction=r_opts.get("static_correction", True))
    rotor = FERotorBend(red, "seal")
    # static position of the seal station (gravity sag), from the slow-time rotor
    hr = harmonic.harmonic_rotor(red, station="seal")
    _, rp = values(r_name)
    ph = hr.parameter_vector({k: v for k, v in rp.items() if k in {q.name for q in hr.parameters}})
    yh = hr.outputs_dict(hr.evaluate_outputs(0.0, [], u=[0.0, 0.0], p=ph))
    x0, y0 = yh["x0_seal"], yh["y0_seal"]

    _, hp = values(h_name)
    tcomp, tp = values(t_name)
    _, t_opts = split_build_options(t_spec.build)
    section = ThermalSection.from_table1()
    arc_t = tp.get("heat_arc", 0.0)
    part = tp.get("heat_partition", 1.0)
    if h_spec.builtin == "rub_mean":
        half_arc = hp["half_arc"]
        factor = part * (math.sin(arc_t) / arc_t if arc_t > 1e-8 else 1.0)
        sliding = hp.get("whirl_sliding", 1.0)
    else:  # rub_heat: the arc is the thermal component's heat_arc
        half_arc = arc_t if arc_t > 0 else 1e-9
        factor = part
        sliding = 1.0
    th0 = hp["theta0"]
    delta0 = x0 * math.cos(th0) + y0 * math.sin(th0)
    f_static = hp["preload"] + hp["k_seal"] * (delta0 - hp["clearance"])
    scale_f = max(abs(hp["preload"]), hp["k_seal"] * max(abs(delta0), abs(hp["clearance"])), 1e-300)
    if abs(f_static) <= 1e-9 * scale_f:
        f_static = 0.0
    if f_static < 0:
        raise StabilityInputError(
            f"{scn.origin}: components.{h_name}: the element does not touch the rotor at its "
            f"static position (preload + k_seal (delta0 - clearance) = {f_static:.4g} N); the "
            "linear loop of eq 41-45 needs contact there (clearance 0, or a preload)")
    contact = "preloaded" if f_static > 0 else "intermittent"
    seal = FrictionElement(friction_coefficient=hp["mu"], stiffness=hp["k_seal"], angle=th0,
                           half_arc=half_arc, strip_length=section.strip_length,
                           rotor_radius=hp["radius"], contact=contact,
                           static_force=f_static * sliding if contact == "preloaded" else 0.0)
    source = seal if factor == 1.0 else ScaledHeatSource(seal, factor)
    real = build_realization(section, n_modes=int(t_opts.get("n_modes", 24)),
                             n_elements=int(t_opts.get("n_elements", 60)))
    loop = ThermalLoop(section, source, rotor, realization=real)
    cfg = LoopConfiguration(
        rotor=red.description, heat_factor=factor,
        seal={"friction_coefficient": seal.friction_coefficient, "stiffness_N_m": seal.stiffness,
              "angle_rad": seal.angle, "half_arc_rad": seal.half_arc,
              "rotor_radius_m": seal.rotor_radius, "contact": contact,
              "static_force_N": f_static, "static_offset_m": [x0, y0]},
        section={"outer_radius_m": section.outer_radius, "inner_radius_m": section.inner_radius,
                 "conductivity": section.conductivity, "h_outer": section.h_outer,
                 "realization_modes": real.n_modes},
        components={"rotor": f"{r_name} ({r_spec.fmu})", "rub": f"{h_name} ({h_spec.fmu})",
                    "thermal": f"{t_name} ({t_spec.fmu})"})
    return loop, cfg


def _pole_dict(pole) -> dict[str, Any] | None:
    if pole is None:
        return None
    return {"real": pole.s.real, "imag": pole.s.imag, "growth_rate_per_s": pole.growth_rate,
            "spiral_rate_rad_s": pole.spiral_rate, "converged": bool(pole.converged),
            "residual": pole.residual}


def _quasi_static_ratio(loop, speed: float, s: complex) -> float | None:
    at = loop.rotor.at_speed(speed)
    lam = np.asarray(getattr(at, "poles", []), complex)
    if lam.size == 0:
        return None
    return float(abs(s) / np.min(np.abs(1j * speed - lam)))


def stability_report(loop, speeds, *, with_thresholds: bool = True):
    """Per-speed records and thresholds (the content of ``stability.json``).

    Returns
    -------
    (records, thresholds, speed_map)

    Example
    -------
    >>> from rotorcosim.optimization.thermal_stability import example_loop
    >>> rec, th, _ = stability_report(example_loop(), [600.0, 635.0])
    >>> [r["stable"] for r in rec], len(th)
    ([True, False], 1)
    """
    from scipy import optimize

    from ..optimization.thermal_stability import growth_rate, speed_map

    m = speed_map(loop, speeds)
    records = []
    for r in m.results:
        pole = r.pole
        records.append({
            "speed_rad_s": r.speed_rad_s,
            "nyquist_encirclements": int(r.nyquist_encirclements),
            "stable": bool(r.stable),
            "sv_bound_max": r.sv_bound_max,
            "sv_bound_satisfied": bool(r.sv_bound_satisfied),
            "dominant_pole": _pole_dict(pole),
            "quasi_static_ratio": (_quasi_static_ratio(loop, r.speed_rad_s, pole.s)
                                   if pole is not None else None),
        })
    thresholds = []
    if with_thresholds:
        for a, b in zip(m.results[:-1], m.results[1:]):
            if a.stable == b.stable or a.pole is None or b.pole is None:
                continue
            ga, gb = a.pole.growth_rate, b.pole.growth_rate
            if np.sign(ga) == np.sign(gb):
                continue
            f = lambda w: growth_rate(loop, w)  # noqa: E731
            thresholds.append(float(optimize.brentq(f, a.speed_rad_s, b.speed_rad_s,
                                                    xtol=1e-6 * b.speed_rad_s, rtol=1e-12)))
    return records, thresholds, m


def _plot_speeds(speeds: np.ndarray, stable: np.ndarray) -> list[float]:
    idx = {0, speeds.size - 1}
    for k in range(speeds.size - 1):
        if stable[k] != stable[k + 1]:
            idx |= {k, k + 1}
    chosen = sorted(idx)
    if len(chosen) > 6:
        inner = [i for i in chosen if i not in (0, speeds.size - 1)][:4]
        chosen = sorted({0, speeds.size - 1, *inner})
    return [float(speeds[i]) for i in chosen]


def _figures(loop, m, thresholds, out: Path) -> dict[str, Path]:
    from ..cosim.plots import save_figure
    from ..optimization.thermal_stability import assess_stability
    from .plots_thermal import nyquist_figure, speed_map_figure, sv_bound_figure

    speeds = m.speeds
    plot_speeds = _plot_speeds(speeds, m.stable)
    res = [assess_stability(loop, w, keep_curves=True) for w in plot_speeds]
    files = {"nyquist": save_figure(nyquist_figure(res, zoom=3.0), out / "nyquist.png")}
    if thresholds:
        focus = min(res, key=lambda r: min(abs(r.speed_rad_s - t) for t in thresholds))
    else:
        focus = max(res, key=lambda r: float(np.max(np.abs(r.nyquist.L))))
    files["sv_bound"] = save_figure(sv_bound_figure(focus.sv, focus.nyquist.L),
                                    out / "sv_bound.png")
    if speeds.size > 1:
        files["stability_map"] = save_figure(speed_map_figure(m, thresholds=thresholds),
                                             out / "stability_map.png")
    return files


def add_stability_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``stability`` sub-command to an ``argparse`` sub-parser collection.

    Example
    -------
    >>> sub = argparse.ArgumentParser(prog="rotorcosim").add_subparsers()
    >>> add_stability_parser(sub).prog
    'rotorcosim stability'
    """
    p = subparsers.add_parser(
        "stability", help="thermal-bend stability over speed (Nyquist, eq-44 bound, poles)",
        description="Thermal-bend stability of a scenario's rotor and seal (paper eq 41-45) "
                    "over a range of speeds: Nyquist encirclements, the singular-value bound "
                    "of eq 44 and the dominant closed-loop pole at each speed, threshold "
                    "speeds. Writes stability.json, nyquist.png, sv_bound.png and "
                    "stability_map.png into --out.")
    p.add_argument("scenario", nargs="?", default="thermal_spiral", metavar="SCENARIO",
                   help="builtin scenario name or .toml path (default: thermal_spiral)")
    p.add_argument("--speeds", default="100:1000:91", metavar="START:STOP:N",
                   help="N evenly spaced speeds in rad/s (default: 100:1000:91)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default: runs/<scenario>-stability)")
    p.add_argument("--no-plots", action="store_true", help="write stability.json only")
    p.add_argument("-q", "--quiet", action="store_true", help="no per-speed table")
    p.set_defaults(func=main_stability)
    return p


def _err(msg: str) -> int:
    print(f"rotorcosim stability: error: {msg}", file=sys.stderr)
    return 2


def main_stability(args) -> int:
    """Run ``rotorcosim stability`` with parsed ``args``; return the exit status.

    0: done; 2: bad input (one error line on stderr, no files written).
    """
    from ..cosim.loading import load_scenario
    from ..cosim.results import write_summary
    from ..cosim.scenario import ScenarioError
    from ..models.component import ComponentError

    t0 = time.perf_counter()
    try:
        speeds = parse_speeds(args.speeds)
        scn = load_scenario(args.scenario)
        loop, cfg = loop_from_scenario(scn)
    except (StabilityInputError, ScenarioError, ComponentError) as exc:
        return _err(str(exc).splitlines()[0])
    out = Path(args.out) if args.out else Path("runs") / f"{scn.name}-stability"
    if out.exists() and not out.is_dir():
        return _err(f"--out: expected a folder, found the file {out}")
    records, thresholds, m = stability_report(loop, speeds)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    if not getattr(args, "no_plots", False):
        files = _figures(loop, m, thresholds, out)
    report = {
        "scenario": scn.name, "origin": scn.origin,
        "configuration": cfg.as_dict(),
        "speeds_rad_s": {"start": float(speeds[0]), "stop": float(speeds[-1]),
                         "n": int(speeds.size)},
        "thresholds_rad_s": thresholds,
        "n_unstable": int(np.sum(~m.stable)),
        "nyquist_agrees_with_pole": bool(np.array_equal(m.stable, m.growth_rate < 0)),
        "speeds": records,
        "plots": {k: v.name for k, v in files.items()},
        "wall_time_s": time.perf_counter() - t0,
    }
    files["json"] = out / "stability.json"
    write_summary(report, files["json"])
    if not getattr(args, "quiet", False):
        print("speed: rotor speed (rad/s); N: clockwise encirclements of the point 1 by "
              "psi_T0/psi_u0 (Nyquist, eq 43; stable if N = 0); eq44 max: largest value over "
              "frequency of the singular-value bound of eq 44 (< 1 is sufficient for "
              "stability); growth, spiral: real and imaginary parts of the dominant pole")
        print(f"{'speed':>9} {'N':>3} {'stable':>7} {'eq44 max':>10} {'growth 1/s':>12} "
              f"{'spiral rad/s':>13}")
        for r in records:
            p = r["dominant_pole"] or {}
            print(f"{r['speed_rad_s']:9.2f} {r['nyquist_encirclements']:3d} "
                  f"{str(r['stable']):>7} {r['sv_bound_max']:10.3g} "
                  f"{p.get('growth_rate_per_s', float('nan')):12.5g} "
                  f"{p.get('spiral_rate_rad_s', float('nan')):13.5g}")
    th = ", ".join(f"{t:.3f}" for t in thresholds) or "none"
    print(f"{scn.name}: {speeds.size} speeds, {report['n_unstable']} unstable, thresholds "
          f"{th} rad/s; results in {out}")
    return 0
