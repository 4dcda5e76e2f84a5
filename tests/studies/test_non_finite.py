"""Non-finite blow-ups are traced to the first non-finite variable and its component."""

from __future__ import annotations

import pytest

from rotorcosim.cosim.loading import load_scenario
from rotorcosim.cosim.run import run_scenario


def fig9_with(tmp_path, old: str, new: str):
    text = load_scenario("fig9").text
    assert old in text
    text = (text.replace(old, new).replace("stop_time = 0.3", "stop_time = 0.001")
            .replace("time = 0.15", "time = 0.0005"))
    path = tmp_path / "fig9.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_an_extreme_parameter_is_named_not_the_step(tmp_path, engine):
    path = fig9_with(tmp_path, "speed = 1000.0 }", "speed = 1e300 }")
    r = run_scenario(path, out_dir=tmp_path / "out", quiet=True, plots=False, engine=engine)
    assert r.partial
    assert r.error.startswith("component rotor: fmi2DoStep at t = 0 s returned fmi2Error: "
                              "fmi2DoStep: the state became non-finite in [0, 1e-05]: first "
                              "non-finite state "), r.error
    assert "largest parameter or input: speed = 1e+300" in r.error
    assert r.results.report.error_component == "rotor"


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_a_non_finite_input_is_traced_to_the_component_that_made_it(tmp_path, engine):
    path = fig9_with(tmp_path, '"rotor.x" = 5.0e-4', '"rotor.x" = 1e300')
    r = run_scenario(path, out_dir=tmp_path / "out", quiet=True, plots=False, engine=engine)
    assert r.partial
    # not "rotor: fx_tdb: expected a finite value": the contact model made the NaN
    assert r.error.startswith("component rotor: fmi2SetReal at t = 0 s returned fmi2Error: "
                              "fmi2SetReal: fx_tdb: expected a finite value, found "), r.error
    assert "; traced: the first non-finite value at t = 0 s is tdb.fx = nan" in r.error
    assert "produced by component tdb from finite inputs (largest: x_r = 1e+300)" in r.error
    assert "it reached rotor.fx_tdb" in r.error
    assert r.results.report.error_component == "tdb"
    assert "\n" not in r.error


def test_a_connection_that_overflows_is_named(tmp_path):
    """A finite output times a connection factor is infinite: the connection is the cause."""
    text = """
[experiment]
stop_time = 0.05
step = 1e-4

[components.rotor]
fmu = "builtin:jeffcott"

[[connections]]
from = "rotor.x"
to = "rotor.fx"
factor = 1e12
"""
    path = tmp_path / "unstable.toml"
    path.write_text(text)
    r = run_scenario(path, out_dir=tmp_path / "out", quiet=True)
    assert r.partial
    head, _, traced = r.error.partition("; traced: ")
    assert head.endswith("fmi2SetReal: fx: expected a finite value, found inf")
    assert traced.startswith(f"the first non-finite value at t = {r.results.time[-1]:.9g} s is "
                             "rotor.fx = inf: connection rotor.x -> rotor.fx (factor 1e+12, "
                             "offset 0) turned rotor.x = "), traced
