"""The FMU's quiet substep (dormant laws skipped out of contact) gives the full substep's numbers."""

import dataclasses

import casadi as ca
import numpy as np
import pytest
from fmpy import simulate_fmu

from rotorcosim.fmus import build_fmu
from rotorcosim.models.component import ComponentBuilder


def _bouncer():
    """A mass on a spring, pushed into a Hertzian wall at ``x = gap`` by the input ``f``."""
    b = ComponentBuilder("bouncer")
    k = b.parameter("k", 1e4)
    kc = b.parameter("kc", 1e9)
    gap = b.parameter("gap", 1e-3)
    f = b.input("f")
    x = b.state("x")
    v = b.state("v")
    pen = x - gap
    wall = -kc * ca.fmax(pen, 0.0) ** 1.5 * (1.0 + 0.3 * ca.tanh(v / 0.01))
    b.der(x, v)
    b.der(v, f - k * x + b.dormant(wall, pen))
    b.output("x_out", x)
    b.output("v_out", v)
    b.output("wall", wall)
    return b.build()


@pytest.mark.slow
def test_with_and_without_the_quiet_substep_the_same_bits(tmp_path):
    c = _bouncer()
    plain = dataclasses.replace(c, f_quiet=None, guard=None)
    paths = [build_fmu(c, tmp_path / "quiet", n_substeps=10),
             build_fmu(plain, tmp_path / "plain", n_substeps=10)]
    assert "bouncer_step_quiet" in _symbols(paths[0]) and "bouncer_step_quiet" not in _symbols(paths[1])
    res = [simulate_fmu(str(p), stop_time=0.2, step_size=1e-4, output_interval=1e-4,
                        start_values={"f": 15.0}, output=["x_out", "v_out", "wall"])
           for p in paths]
    wall = res[0]["wall"]
    assert (wall < 0).sum() > 50 and (wall == 0).sum() > 500   # impacts and free flight
    for name in ("x_out", "v_out", "wall"):
        assert np.array_equal(res[0][name], res[1][name]), name


def _symbols(fmu) -> str:
    import zipfile

    with zipfile.ZipFile(fmu) as z:
        so = next(n for n in z.namelist() if n.endswith(".so"))
        return z.read(so).decode("latin-1")
