"""Summary of the drop scenarios: AMB power loss, a flexible rotor on two TDBs.

Called by the ``[summary]`` hook of the builtin scenarios ``drop`` and
``drop_backward`` with the run's results; the figures are those a drop test
(ISO 14839, API 617) is judged by, per TDB (``tdbs``): peak contact force,
contact fraction after the drop, whirl direction and frequency ratio; and for
the machine: rotor speed at the start and at the end, the dissipated energy
and the energy balance.

Whirl (:func:`whirl_series`): the complex orbit ``z = x + i y`` of the rotor
at the TDB plane, its unwrapped phase fitted by a straight line over sliding
windows gives the whirl frequency ``omega`` (rad/s, positive in the sense of
rotation); a window counts as whirl when the phase advances steadily (a tenth of
a turn or more, straight-line fit ``R^2 >= 0.9``) while in contact; ``omega / Omega`` is compared with the rolling value of eq 46,
``omega = -(R_b / c_rb) Omega`` for backward whirl (:func:`rolling_ratio`).

Energy balance (:func:`energy_balance`): the change of the stored energy
(rotor kinetic with spin, rotor potential, TDB rings, mounts, contacts and
races) plus the dissipated energy (TDB friction, contact hysteresis, mount
damping, race drag; rotor damping) equals the work of the AMBs and the drive
(and of moving TDB bases); the residual is reported relative to the
dissipated energy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Sequence

import numpy as np

from ..cosim.contact_metrics import contact_fraction, window
from ..cosim.scenario import parse_scenario

__all__ = ["WhirlSeries", "whirl_series", "classify_whirl", "rolling_ratio", "energy_balance",
           "summarize"]

WhirlDirection = Literal["forward", "backward", "none"]


@dataclass(frozen=True)
class WhirlSeries:
    """Whirl over sliding windows of an orbit.

    Attributes
    ----------
    time:
        Window centres (s).
    frequency:
        Whirl frequency ``omega`` (rad/s): slope of the unwrapped phase of ``z``.
    speed:
        Mean rotor speed ``Omega`` in the window (rad/s).
    turns:
        Phase travelled in the window, in turns (signed).
    contact:
        Fraction of the window in contact (1 if no contact signal was given).
    linearity:
        ``R^2`` of the straight-line fit of the phase (1: a steady whirl).
    """

    time: np.ndarray
    frequency: np.ndarray
    speed: np.ndarray
    turns: np.ndarray
    contact: np.ndarray
    linearity: np.ndarray

    @property
    def ratio(self) -> np.ndarray:
        """``omega / Omega`` (nan where the rotor does not turn)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(np.abs(self.speed) > 0, self.frequency / self.speed, np.nan)


def whirl_series(t, x, y, speed, *, window_s: float = 0.01, contact=None,
                 start: float | None = None) -> WhirlSeries:
    """Whirl frequency of the orbit ``x + i y`` over windows of ``window_s`` (half overlap).

    Example
    -------
    >>> t = np.linspace(0.0, 0.1, 1001)
    >>> w = whirl_series(t, np.cos(-300 * t), np.sin(-300 * t), np.full(t.size, 10.0))
    >>> round(float(np.median(w.ratio)), 6)
    -30.0
    """
    t = np.asarray(t, float)
    z = np.asarray(x, float) + 1j * np.asarray(y, float)
    phase = np.unwrap(np.angle(z))
    speed = np.asarray(speed, float)
    inside = np.ones(t.size, bool) if contact is None else np.asarray(contact) > 0.5
    t0 = float(t[0]) if start is None else float(start)
    rows = []
    a = t0
    while a + window_s <= t[-1] + 1e-12:
        m = (t >= a) & (t <= a + window_s)
        if m.sum() >= 3:
            slope, icpt = np.polyfit(t[m] - a, phase[m], 1)
            resid = phase[m] - (slope * (t[m] - a) + icpt)
            spread = float(np.sum((phase[m] - phase[m].mean()) ** 2))
            r2 = 1.0 - float(np.sum(resid**2)) / spread if spread > 0 else 0.0
            rows.append((a + 0.5 * window_s, slope, float(np.mean(speed[m])),
                         slope * window_s / (2 * np.pi), float(np.mean(inside[m])), r2))
        a += 0.5 * window_s
    cols = np.asarray(rows, float).reshape(-1, 6).T
    return WhirlSeries(*cols)


def classify_whirl(series: WhirlSeries, *, min_turns: float = 0.1, min_linearity: float = 0.9,
                   min_contact: float = 0.5,
                   min_share: float = 0.2) -> tuple[WhirlDirection, float | None]:
    """Direction and frequency ratio of the whirl that dominates ``series``.

    A window whirls if the orbit turns steadily in it (at least ``min_turns``,
    phase fit ``R^2 >= min_linearity``) while the rotor is in contact for
    ``min_contact`` of it; forward if it turns with the rotation, backward
    against it. The TDB's direction is the more frequent of
    the two if whirling windows are at least ``min_share`` of all windows
    (else ``"none"``); the ratio is the median ``omega / Omega`` of the windows
    of that direction.
    """
    ratio = series.ratio
    whirling = ((np.abs(series.turns) >= min_turns) & (series.linearity >= min_linearity)
                & (series.contact >= min_contact) & np.isfinite(ratio))
    if series.time.size == 0 or whirling.sum() < min_share * series.time.size:
        return "none", None
    forward = whirling & (ratio > 0)
    backward = whirling & (ratio < 0)
    if backward.sum() > forward.sum():
        return "backward", float(np.median(ratio[backward]))
    return "forward", float(np.median(ratio[forward]))


def rolling_ratio(bore_radius: float, clearance: float) -> float:
    """Eq 46: ``|omega / Omega| = R_b / c_rb`` of backward whirl in pure rolling."""
    return bore_radius / clearance


def energy_balance(results, *, rotor: str, tdbs: Sequence[str],
                   amb_stations: Sequence[str]) -> dict[str, Any]:
    """Energy bookkeeping of a drop run (see the module docstring); J and relative residual.

    ``amb_stations``: rotor stations whose force work is the AMBs' (``work_<station>``).
    Needs the energy outputs of a free-spin rotor and of TDBs built with ``energy=True``.
    """
    def last(name):
        return results[name] - results[name][0]

    stored = (last(f"{rotor}.kinetic_energy") + last(f"{rotor}.potential_energy")
              + sum(last(f"{b}.stored_energy") for b in tdbs))
    dissipated = last(f"{rotor}.energy_damping") + sum(last(f"{b}.energy_dissipated")
                                                      for b in tdbs)
    amb_work = sum(last(f"{rotor}.work_{s}") for s in amb_stations)
    work = amb_work + last(f"{rotor}.work_drive") + sum(last(f"{b}.work_base") for b in tdbs)
    residual = stored + dissipated - work
    scale = max(float(dissipated[-1]), 1e-300)
    return {
        "stored_change_J": float(stored[-1]),
        "dissipated_J": float(dissipated[-1]),
        "amb_work_J": float(amb_work[-1]),
        "drive_work_J": float(last(f"{rotor}.work_drive")[-1]),
        "base_work_J": float(sum(last(f"{b}.work_base")[-1] for b in tdbs)),
        "residual_J": float(residual[-1]),
        "relative_residual": float(abs(residual[-1]) / scale),
        "max_relative_residual": float(np.max(np.abs(residual)) / scale),
    }


def _parameter(meta, comp: str, name: str) -> float:
    """The value component ``comp``'s parameter ``name`` had in the run."""
    return float(meta["fmus"][comp]["parameter_values"][name])


def _drop_time(scn, ambs: Sequence[str]) -> float:
    for ev in sorted(scn.events, key=lambda e: e.time):
        if any(f"{a}.actuator.amplifier_power" in ev.values and
               ev.values[f"{a}.actuator.amplifier_power"] < 1.0 for a in ambs):
            return float(ev.time)
    raise ValueError(f"no event sets {[f'{a}.actuator.amplifier_power' for a in ambs]} below 1")


def summarize(results, *, rotor: str = "rotor", tdbs: Sequence[str] = ("tdb1", "tdb2"),
              stations: Sequence[str] = ("tdb", "tdb2"), ambs: Sequence[str] = ("amb1", "amb2"),
              amb_stations: Sequence[str] = ("amb", "amb2"), whirl_window: float = 0.01,
              out_dir: str | None = None) -> dict[str, Any]:
    """The drop figures of a run (see the module docstring); plots into ``out_dir``."""
    meta = results.metadata
    scn = parse_scenario(meta["scenario_text"], origin=meta.get("scenario_origin", "scenario"))
    t = results.time
    t_drop = _drop_time(scn, ambs)
    after = window(t, (t_drop, float(t[-1])))
    speed = results[f"{rotor}.speed_out"]
    entries, series, rollings = [], {}, {}
    for tdb, st in zip(tdbs, stations):
        f = results[f"{tdb}.f_normal"]
        contact = results[f"{tdb}.contact"]
        w = whirl_series(t, results[f"{rotor}.x_{st}"], results[f"{rotor}.y_{st}"], speed,
                         window_s=whirl_window, contact=contact, start=t_drop)
        direction, ratio = classify_whirl(w)
        rolling = rolling_ratio(_parameter(meta, tdb, "bore_radius"),
                                _parameter(meta, tdb, "clearance"))
        series[tdb] = w
        rollings[tdb] = rolling
        entries.append({
            "name": tdb,
            "peak_contact_force_N": float(np.max(f[after])),
            "contact_fraction": contact_fraction(t, f > 0.0, (t_drop, float(t[-1]))),
            "whirl_direction": direction,
            "whirl_frequency_ratio": ratio,
            "rolling_ratio_eq46": -rolling,
            "whirl_ratio_over_eq46": (abs(ratio) / rolling if ratio is not None else None),
        })
    balance = energy_balance(results, rotor=rotor, tdbs=tdbs, amb_stations=amb_stations)
    out: dict[str, Any] = {
        "scenario": scn.name,
        "drop_time_s": t_drop,
        "tdbs": entries,
        "speed_initial_rad_s": float(speed[0]),
        "speed_final_rad_s": float(speed[-1]),
        "energy_dissipated_J": balance["dissipated_J"],
        "energy_balance": balance,
        "algorithm": meta.get("algorithm", scn.experiment.algorithm),
        "step_s": scn.experiment.step,
        "steps": int(meta.get("steps_done", meta.get("steps", 0))),
        "wall_time_s": float(meta.get("wall_time_s", float("nan"))),
    }
    if out_dir is not None:
        from .drop_plots import drop_figures

        clearance = [_parameter(meta, b, "clearance") for b in tdbs]
        out["plots"] = {k: str(v) for k, v in drop_figures(
            results, out_dir, rotor=rotor, tdbs=tdbs, stations=stations, clearance=clearance,
            whirl=series, rolling=rollings, t_drop=t_drop).items()}
    return out
