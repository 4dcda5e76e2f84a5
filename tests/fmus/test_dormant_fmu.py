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


def _run(fmu, f, stop=0.2, step=1e-4):
    return simulate_fmu(str(fmu), stop_time=stop, step_size=step, output_interval=step,
                        start_values={"f": f}, output=["x_out", "v_out", "wall"])


@pytest.mark.slow
def test_quiet_substeps_in_free_flight_are_single_rk4_steps(tmp_path):
    # f = 5 N on k = 1e4 N/m: the mass swings to 1 mm at most, never reaching the wall
    # at 1 mm + 1 um
    c = bouncer()
    quiet = build_fmu(c.with_defaults({"gap": 1.001e-3}), tmp_path / "q",
                      n_substeps=10, quiet_substeps=2)
    coarse = build_fmu(c.with_defaults({"gap": 1.001e-3}), tmp_path / "c", n_substeps=2)
    fine = build_fmu(c.with_defaults({"gap": 1.001e-3}), tmp_path / "f", n_substeps=10)
    rq, rc, rf = (_run(p, 5.0) for p in (quiet, coarse, fine))
    assert (rq["wall"] == 0).all() and rq["x_out"].max() > 0.9e-3
    for name in ("x_out", "v_out"):
        assert np.array_equal(rq[name], rc[name]), name
    assert not np.array_equal(rq["x_out"], rf["x_out"])  # the 10 substeps were not taken


@pytest.mark.slow
def test_quiet_substeps_resolve_each_impact_with_the_substeps(tmp_path):
    """Impacts are integrated with n_substeps: the orbit keeps the accuracy of the fine grid.

    Against a reference of 100 substeps, 2 quiet steps per communication step lose
    little over 10 substeps everywhere, while 2 substeps everywhere lose far more (the
    stiff wall is under-resolved).
    """
    c = bouncer()
    fmus = {"quiet": build_fmu(c, tmp_path / "q", n_substeps=10, quiet_substeps=2),
            "fine": build_fmu(c, tmp_path / "f", n_substeps=10),
            "coarse": build_fmu(c, tmp_path / "c", n_substeps=2),
            "ref": build_fmu(c, tmp_path / "r", n_substeps=100)}
    res = {k: _run(p, 15.0) for k, p in fmus.items()}
    wall = res["ref"]["wall"]
    assert (wall < 0).sum() > 50 and (wall == 0).sum() > 500   # impacts and free flight
    err = {k: np.max(np.abs(res[k]["x_out"] - res["ref"]["x_out"]))
           for k in ("quiet", "fine", "coarse")}
    assert err["quiet"] < 2.0 * err["fine"] + 1e-12, err
    assert err["coarse"] > 10.0 * err["quiet"], err


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2"])
def test_quiet_substeps_must_be_a_positive_integer(tmp_path, bad):
    from rotorcosim.fmus import BuildError

    with pytest.raises(BuildError, match=r"bouncer: quiet_substeps must be an integer >= 1, "
                                         r"found " + repr(bad).replace(".", r"\.")):
        build_fmu(bouncer(), tmp_path, quiet_substeps=bad)


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_the_model_description_says_what_the_quiet_step_does(tmp_path, fmi_version):
    from fmpy import read_model_description

    def described(fmu):
        md = read_model_description(str(fmu))
        return next(v.description for v in md.modelVariables if v.name == "n_substeps")

    plain = build_fmu(bouncer(), tmp_path / "p", n_substeps=10, fmi_version=fmi_version)
    quiet = build_fmu(bouncer(), tmp_path / "q", n_substeps=10, quiet_substeps=2,
                      fmi_version=fmi_version)
    assert described(plain) == "integrator substeps per communication step"
    assert described(quiet) == ("integrator substeps per communication step; while every "
                                "dormant law (contact) stays dormant, 2 RK4 step(s) per "
                                "communication step instead")
