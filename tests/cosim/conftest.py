"""Fixtures of the co-simulation tests: the two-rotor system, failing chains, program runs.

The two-rotor system is two Jeffcott rotors ``a`` and ``b`` (``b`` without
unbalance) coupled through the massless spring ``s`` of
:func:`rotorcosim.models.examples.rotor_spring`, whose forces depend directly
on its inputs (direct feedthrough). Its FMUs are built once per test run and
shared by the engine, extrapolation and convergence tests; its monolithic
model (the same components composed and integrated by CVODES) is the accuracy
reference.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.cosim.engine import fastpath as fp
from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi
from rotorcosim.cosim.system import Connection, System
from rotorcosim.fmus import build_fmu
from rotorcosim.models.compose import compose
from rotorcosim.models.examples import blowup, first_order_lag, nan_after
from rotorcosim.models.examples import rotor_spring
from rotorcosim.models.jeffcott import jeffcott
from rotorcosim.models.simulate import simulate as simulate_model

#: the spring between the rotors: positions in, forces out
ROTOR_CONNECTIONS = [("a.x", "s.x1"), ("a.y", "s.y1"), ("b.x", "s.x2"), ("b.y", "s.y2"),
                     ("s.f1x", "a.fx"), ("s.f1y", "a.fy"), ("s.f2x", "b.fx"), ("s.f2y", "b.fy")]


class TwoRotors:
    """The FMUs of the two-rotor system and the systems and references made of them.

    ``fmus`` maps ``"jeffcott"`` (both rotors, 2 substeps) and ``"spring"`` to
    their FMU paths; rotor ``b`` runs with ``e = 0`` (no unbalance).
    ``connections`` is the plain coupling, ``scaled`` the same with the force
    on ``b.fy`` scaled by 1.5 and offset by 0.25 N.
    """

    defaults = {"b": {"e": 0.0}}
    connections = ROTOR_CONNECTIONS
    scaled = ROTOR_CONNECTIONS[:7] + [Connection("s.f2y", "b.fy", 1.5, 0.25,
                                                 declared_factor=True)]

    def __init__(self):
        self.fmus = {"jeffcott": build_fmu(jeffcott(), n_substeps=2),
                     "spring": build_fmu(rotor_spring())}

    def parameters(self, parameters=None) -> dict:
        """``defaults`` updated by ``{component: {parameter: value}}``."""
        out = {c: dict(p) for c, p in self.defaults.items()}
        for c, p in (parameters or {}).items():
            out.setdefault(c, {}).update(p)
        return out

    def system(self, connections=ROTOR_CONNECTIONS, *, parameters=None, **options) -> System:
        """The system of the FMUs (``options``: ``step_ratios``, ``order``)."""
        return System({"s": self.fmus["spring"], "a": self.fmus["jeffcott"],
                       "b": self.fmus["jeffcott"]}, connections,
                      parameters=self.parameters(parameters), **options)

    def monolithic(self, t, *, parameters=None):
        """``(a.x, b.x)`` of the monolithic model at the times ``t``."""
        mono = compose("two_rotors", {"a": jeffcott(), "b": jeffcott(), "s": rotor_spring()},
                       ROTOR_CONNECTIONS)
        flat = {f"{c}.{k}": v for c, ps in self.parameters(parameters).items()
                for k, v in ps.items()}
        res = simulate_model(mono, np.asarray(t, float), parameters=flat, rtol=1e-12,
                             atol=1e-16)
        return res.output("a.x"), res.output("b.x")


@pytest.fixture(scope="session")
def two_rotors() -> TwoRotors:
    return TwoRotors()


@pytest.fixture(scope="session")
def chain_fmus() -> dict:
    """FMUs that fail mid-run, and the first-order lag they drive.

    ``root``: output ``sqrt(T - t)`` turns NaN after 3.05 ms; ``blowup``:
    state blows up at 10 ms; ``blowup_driven``: the same with an input (that
    does not act), to close a loop through the lag.
    """
    return {"root": build_fmu(nan_after(), n_substeps=1),
            "blowup": build_fmu(blowup(), n_substeps=1),
            "blowup_driven": build_fmu(blowup(with_input=True), n_substeps=1),
            "lag": build_fmu(first_order_lag(), n_substeps=1)}


def program_recording(system, *, engine, mode, step, n_steps, record, extrapolation="none",
                      buffer_rows=4096, decimation=1):
    """Run the compiled program of master ``mode`` on fresh instances with loop ``engine``.

    The program is the one the run path makes (:func:`~rotorcosim.cosim.engine.fastpath.
    master_program` of the master set up on the system's slaves); ``engine`` is the C
    loop (``"compiled"``) or its Python twin (``"python"``).
    """
    slaves = system.instantiate(0.0, None)
    try:
        cls = GaussSeidel if mode == "gauss-seidel" else Jacobi
        alg = cls(step=step, extrapolation=extrapolation, engine="python")
        alg.setup(system, slaves)
        prog = fp.master_program(alg, record=list(record))
        alg.close()
        loop = fp.make_loop(prog, engine=engine, buffer_rows=buffer_rows, decimation=decimation)
        return fp.collect(loop, n_steps=n_steps)
    finally:
        for s in slaves.values():
            s.free()


@pytest.fixture(scope="session")
def program_run():
    """:func:`program_recording`."""
    return program_recording
