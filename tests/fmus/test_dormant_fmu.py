"""The FMU's quiet substep (dormant laws skipped out of contact) gives the full substep's numbers."""

import dataclasses

import numpy as np
import pytest
from fmpy import simulate_fmu

from rotorcosim.fmus import build_fmu

from dormant_support import bouncer


@pytest.mark.slow
def test_with_and_without_the_quiet_substep_the_same_bits(tmp_path):
    c = bouncer()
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
