"""Summary of the paper's Fig. 9 scenario: passive rub, then TDB whirl actuation.

Called by the scenario's ``[summary]`` hook (``rotorcosim.studies.fig9:summarize``)
with the run's :class:`~rotorcosim.cosim.results.Results`; the figures are
those the paper quotes:

- ``passive.peak_contact_force_N``: largest contact force before actuation;
- ``passive.mean_contact_force_N``, ``passive.contact_force_4x_amplitude_N``
  (amplitude of the 4Ω harmonic of the contact-force magnitude) and
  ``passive.contact_fraction`` over the ``mean_window`` (default 0.10–0.15 s);
- ``active``: the actuation event (start, whirl amplitude and phase),
  ``last_contact_s``, ``contact_fraction_final`` over the last
  ``final_window`` seconds, and ``recovered`` = no contact in that window;
- ``spectrum``: the window and harmonic of the 4Ω figure, so that
  ``contact_spectrum.png`` shows the spectrum over that window with the 4Ω line
  marked and labelled with the quoted amplitude.

The rotor mass, eccentricity and speed (for ``unbalance_force_N``) and the
actuation are read from the scenario text stored in the results, so the
summary cannot drift from what was simulated.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..cosim.contact_metrics import contact_fraction, harmonic_amplitude
from ..cosim.results import ROW_BLOCK
from ..cosim.scenario import parse_scenario

__all__ = ["summarize"]


def _parameter(meta, comp: str, name: str) -> float:
    """The value component ``comp``'s parameter ``name`` had in the run."""
    return float(meta["fmus"][comp]["parameter_values"][name])


def _window(results, name: str, span: tuple[float, float]):
    """``(time, column name)`` of the samples in ``span``."""
    rows = results.rows(span)
    return results.column("time", rows), results.column(name, rows)


def _last_contact(results, force: str) -> float | None:
    """:func:`~rotorcosim.cosim.contact_metrics.last_contact_time` of ``force > 0``.

    The column is read backwards a block at a time.
    """
    for hi in range(len(results), 0, -ROW_BLOCK):
        lo = max(0, hi - ROW_BLOCK)
        hit = np.flatnonzero(results.column(force, slice(lo, hi)) > 0.0)
        if hit.size:
            k = lo + int(hit[-1])
            return float(results.column("time", slice(k, k + 1))[0])
    return None


def summarize(results, *, rotor: str = "rotor", tdb: str = "tdb",
              force: str = "tdb.f_normal", passive_end: float | None = None,
              mean_window: float = 0.05, final_window: float = 0.05,
              harmonic: float = 4.0) -> dict[str, Any]:
    """The Fig. 9 figures of a run (see the module docstring)."""
    meta = results.metadata
    scn = parse_scenario(meta["scenario_text"], origin=meta.get("scenario_origin", "scenario"))
    m = _parameter(meta, rotor, "mass")
    e = _parameter(meta, rotor, "unbalance_eccentricity")
    speed = _parameter(meta, rotor, "speed")
    # the windows' rows only (results kept on disk are read a block at a time, never whole)
    t_start = float(results.column("time", slice(0, 1))[0])
    t_end = float(results.column("time", slice(-1, None))[0])
    actuation = next((ev for ev in sorted(scn.events, key=lambda ev: ev.time)
                      if f"{tdb}.whirl_amplitude" in ev.values), None)
    t_act = actuation.time if actuation is not None else (passive_end or t_end)
    if passive_end is None:
        passive_end = t_act
    f_passive = results.column(force, results.rows((t_start, passive_end)))
    span = (passive_end - mean_window, passive_end)
    t_span, f_span = _window(results, force, span)
    out: dict[str, Any] = {
        "scenario": scn.name,
        "unbalance_force_N": m * e * speed**2,
        "passive": {
            "peak_contact_force_N": float(np.max(f_passive)) if f_passive.size else 0.0,
            "mean_contact_force_N": float(np.mean(f_span)),
            "contact_force_4x_amplitude_N": harmonic_amplitude(t_span, f_span, harmonic * speed,
                                                               span),
            "contact_fraction": contact_fraction(t_span, f_span > 0.0, span),
            "window_s": list(span),
        },
    }
    final = (t_end - final_window, t_end)
    t_final, f_final = _window(results, force, final)
    active = {
        "actuation_start_s": t_act if actuation is not None else None,
        "whirl_amplitude_m": (actuation.values.get(f"{tdb}.whirl_amplitude")
                              if actuation is not None else 0.0),
        "whirl_phase_rad": (actuation.values.get(f"{tdb}.whirl_phase",
                                                 _parameter(meta, tdb, "whirl_phase"))
                            if actuation is not None else None),
        "recovered": bool(not np.any(f_final > 0.0)),
        "last_contact_s": _last_contact(results, force),
        "contact_fraction_final": contact_fraction(t_final, f_final > 0.0, final),
    }
    out["active"] = active
    # what contact_spectrum.png shows: the window of the harmonic figure above, its line marked
    out["spectrum"] = {"window_s": list(span), "orders": [harmonic],
                       "amplitudes": [out["passive"]["contact_force_4x_amplitude_N"]]}
    out["algorithm"] = meta.get("algorithm", scn.experiment.algorithm)
    out["step_s"] = scn.experiment.step
    out["steps"] = int(meta.get("steps_done", meta.get("steps", 0)))
    out["wall_time_s"] = float(meta.get("wall_time_s", float("nan")))
    return out
