"""Where the passive Fig. 9 system settles from many initial contacts: free, rub or bouncing.

Command::

    .venv/bin/python benchmarks/bench_bounce_survey.py [--stop-time 0.4] [--workers 2]
                                                       [--out runs/bench_bounce_survey]

The Fig. 9 scenario without its actuation (rigid Table 1 rotor, 8-pole AMB with each
pole's own gap, TDB ring on its mount, Hertz contact, mu = 0.05) is swept on Dask over
the initial unbalance phase (8 values over a revolution) and the rotor's initial velocity
at the contact point (c_rb, 0): ``vx`` (into the TDB) 0.05 / 0.2 / 0.5 / 0.8 m/s and ``vy``
-0.6 ... 0.6 m/s (5 values), 160 runs. Each run is classified by the contact fraction of
its last 0.05 s: 0 free (orbit A), above 0.98 a continuous rub, anything between
intermittent (bouncing that persists). A trapped bounce orbit of Table 1 with any
basin of attraction would show up as intermittent runs.

Measured here (0.4 s per run, 53 s on 2 workers): free 64, rub 96, intermittent 0 —
consistent with the impulsive analysis, which finds no bounce orbit for Table 1
(tests/optimization/test_bounce_table1.py).
"""

from __future__ import annotations

import argparse
import collections
import tempfile
import time
from pathlib import Path

from rotorcosim.cosim.sweep import sweep
from rotorcosim.optimization.verify import scenario_with_events

GRID = {"rotor.unbalance_phase": "0:5.497787143782138:8",
        "initial.rotor.vx": [0.05, 0.2, 0.5, 0.8],
        "initial.rotor.vy": [-0.6, -0.3, 0.0, 0.3, 0.6]}


def survey_scenario(stop_time: float) -> str:
    """Fig. 9 without actuation, run for ``stop_time`` seconds."""
    import tomli_w
    import tomllib

    data = tomllib.loads(scenario_with_events("fig9", [], name="bounce_survey",
                                              description="passive Fig. 9, initial-state survey"))
    data["experiment"]["stop_time"] = float(stop_time)
    data.pop("events", None)
    # the approach velocity the TDB latches before the first impact (it varies with vx;
    # 0.3 m/s is the middle of the grid and only sets the damping of that first impact)
    data["initial"]["tdb.approach_velocity"] = 0.3
    return tomli_w.dumps(data)


def classify(fraction: float) -> str:
    return "free" if fraction == 0.0 else ("rub" if fraction > 0.98 else "intermittent")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop-time", type=float, default=0.4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/bench_bounce_survey")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bounce_survey.toml"
        path.write_text(survey_scenario(a.stop_time))
        t0 = time.perf_counter()
        res = sweep(path, GRID, out_dir=a.out, workers=a.workers, plot=False)
        wall = time.perf_counter() - t0
    fates = collections.Counter()
    for row in res.rows:
        if row.get("status") != "complete":
            fates["failed"] += 1
            continue
        fates[classify(float(row["passive.contact_fraction"]))] += 1
    print(f"{len(res.rows)} runs of {a.stop_time} s in {wall:.1f} s on {a.workers} workers")
    print(", ".join(f"{k} {fates[k]}" for k in ("free", "rub", "intermittent", "failed")))
    print(f"table: {Path(a.out) / 'sweep.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
