"""doStep cost of the FE rotor FMU: full model vs modal-reduced, as the mesh is refined.

Command::

    .venv/bin/python benchmarks/bench_rotor.py [--elements 5 10 20 40 80] [--steps 2000]
        [--step 1e-5] [--cutoff 2e4]

For each mesh (a uniform Table 1 shaft of ``n`` Timoshenko elements, AMB-like
linear supports at the two bearing planes, stations ``amb``, ``tdb``,
``seal``) it builds two FMUs — the full model on all free DOFs and the modal
reduction (modes below ``--cutoff`` + static correction) — and times ``doStep``
through fmpy's ``FMU2Slave`` at a communication step ``--step``. Both use RK4
with the number of substeps needed for stability, ``ceil(step * w_max / 2.5)``
where ``w_max`` is the highest natural frequency of the model: refining the
mesh adds stiff high-frequency modes to the full model, which is the other
half of its cost. Prints one table row per mesh.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time

import numpy as np


def uniform_table1(n: int):
    """Table 1 shaft with exactly ``n`` elements; stations snapped to the nearest node."""
    from rotorcosim.models.rotor.geometry import Placement, RotorGeometry, ShaftSection
    from rotorcosim.models.rotor.table1 import TABLE1_GEOMETRY_FILE
    from rotorcosim.models.rotor.geometry import load_rotor_geometry

    geo = load_rotor_geometry(TABLE1_GEOMETRY_FILE)
    L = geo.length
    h = L / n
    stations = {s: round(z / h) * h for s, z in geo.stations.items()}
    support = [a for a in geo.attachments if a.kind == "bearing"][0]
    att = (Placement("amb", "bearing", support.values), Placement("amb2", "bearing", support.values))
    return RotorGeometry([ShaftSection(L, geo.sections[0].outer_radius)], material=geo.material,
                         stations=stations, attachments=att, eccentricity=geo.eccentricity,
                         name=f"table1_{n}").build(max_element_length=h)


def time_dostep(path, steps: int, dt: float) -> float:
    """Median wall time of one ``doStep`` (s) over three runs of ``steps`` steps."""
    from bench_fmu import fmu_slave

    fmu, _ = fmu_slave(path)
    runs, t = [], 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(steps):
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
            t += dt
        runs.append((time.perf_counter() - t0) / steps)
    fmu.terminate()
    fmu.freeInstance()
    return sorted(runs)[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, nargs="+", default=[5, 10, 20, 40, 80])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--step", type=float, default=1e-5, help="communication step (s)")
    ap.add_argument("--cutoff", type=float, default=2e4, help="reduction cutoff (rad/s)")
    args = ap.parse_args()
    os.environ.setdefault("ROTORCOSIM_CACHE", tempfile.mkdtemp(prefix="rotorcosim-bench-"))

    import scipy.linalg as sla

    from rotorcosim.fmus import build_fmu, last_build_info
    from rotorcosim.models.rotor.component import rotor_fe_component
    from rotorcosim.models.rotor.reduction import modal_reduction

    stations = ["amb", "tdb", "seal"]
    print(f"communication step {args.step:g} s, RK4, {args.steps} steps x 3 runs (median)")
    print(f"{'elements':>8} {'model':>8} {'states':>7} {'w_max rad/s':>12} {'substeps':>8} "
          f"{'build s':>8} {'doStep us':>10} {'us/substep':>10}")
    for n in args.elements:
        rotor = uniform_table1(n)
        full = rotor.system()
        red = modal_reduction(rotor, cutoff=args.cutoff, correction_stations=stations,
                              bend_station="seal")
        for label, sys_ in (("full", full), ("reduced", red)):
            w_max = math.sqrt(max(sla.eigh(sys_.K, sys_.M, eigvals_only=True)))
            sub = max(1, math.ceil(args.step * w_max / 2.5))
            comp = rotor_fe_component(sys_, name=f"rotor_{label}_{n}", stations=stations,
                                      bend_station="seal")
            path = build_fmu(comp, n_substeps=sub)
            build = last_build_info().seconds
            cost = time_dostep(path, args.steps, args.step)
            print(f"{n:>8} {label:>8} {comp.n_x:>7} {w_max:>12.4g} {sub:>8} {build:>8.2f} "
                  f"{cost * 1e6:>10.2f} {cost * 1e6 / sub:>10.3f}", flush=True)


if __name__ == "__main__":
    np.seterr(all="raise")
    main()
