"""The optimizer on the scenario's own system: roles, identification, swapped FMUs, bad input."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.optimization.actuation import Actuation, assess_actuation
from rotorcosim.optimization.cli import add_optimize_parser
from rotorcosim.optimization.roles import RoleError, problem_from_scenario, scenario_roles

HERE = Path(__file__).resolve().parent
SPLIT = HERE / "scenarios" / "fig9_split.toml"
BLACKBOX = HERE / "scenarios" / "fig9_split_blackbox.toml"
sys.path.insert(0, str(HERE / "third_party"))


def _main(argv):
    p = argparse.ArgumentParser(prog="rotorcosim")
    add_optimize_parser(p.add_subparsers(dest="command"))
    args = p.parse_args(argv)
    return args.func(args)


@pytest.fixture(scope="module")
def user_pid(tmp_path_factory):
    pytest.importorskip("pythonfmu")
    from build import fig9_user_pid

    return fig9_user_pid(tmp_path_factory.mktemp("user_pid"))


def _edited(tmp_path, old, new, name="edited.toml", source=SPLIT):
    text = source.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


def test_roles_inferred_from_builtin_types(user_pid):
    r = scenario_roles("fig9")
    assert (r.rotor, r.tdb, r.amb, r.controller_source) == ("rotor", "tdb", "amb", "equations")
    assert r.counter_prefix == "amb.controller"
    s = scenario_roles(SPLIT)
    assert (s.amb, s.controller, s.actuator) == (None, "controller", "actuator")
    assert s.counter_prefix == "controller" and s.actuators == ("tdb", "amb")
    u = scenario_roles(user_pid)
    assert u.controller_source == "identified" and u.actuators == ("tdb",)
    assert u.ports.inputs == ("x_um", "y_um") and u.ports.outputs == ("ix_ma", "iy_ma")
    assert u.ports.input_factors == (1e6, 1e6) and u.ports.output_factors == (1e-3, 1e-3)


def test_split_amb_is_the_same_problem_as_the_composed_one():
    a, b = problem_from_scenario("fig9"), problem_from_scenario(SPLIT)
    assert b.amb.dynamic_stiffness == pytest.approx(a.amb.dynamic_stiffness, rel=1e-12)
    assert b.problem == a.problem


def _passive(scenario, model):
    ap = problem_from_scenario(scenario, amb_model=model)
    return ap, assess_actuation(ap, Actuation(), bounce=False).equilibria


@pytest.mark.slow
@pytest.mark.parametrize("model", ["linear", "describing-function"])
def test_black_box_identification_reproduces_the_equation_rub_modes(model):
    """The builtin controller FMU identified as a black box: rubs within 1 % and 1 deg."""
    ap_eq, eq = _passive(SPLIT, model)
    ap_bb, bb = _passive(BLACKBOX, model)
    assert ap_bb.amb.identified is not None and ap_eq.amb.identified is None
    assert len(eq) == len(bb) == 2
    for e, b in zip(eq, bb):
        assert b.contact_force_N == pytest.approx(e.contact_force_N, rel=0.01)
        assert abs(b.phase_lag_deg - e.phase_lag_deg) <= 1.0
        assert b.trapped == e.trapped
    ident = ap_bb.amb.identified
    assert ident.fit_residual < 0.05 and ident.counter_rotating < 1e-3


def test_identified_user_controller_has_a_trapped_rub(user_pid):
    ap, eqs = _passive(user_pid, "describing-function")
    assert ap.amb.identified.method == "frequency-response"
    assert [e.trapped for e in eqs] == [True, False]
    # its gains are the builtin's to < 0.5 %: the rub is the builtin's to about as much
    _, ref = _passive(SPLIT, "describing-function")
    assert eqs[0].contact_force_N == pytest.approx(ref[0].contact_force_N, rel=0.01)


def _bad(tmp_path, argv, capsys, *words):
    out = tmp_path / "out"
    assert _main(argv + ["--out", str(out), "--no-verify", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("rotorcosim optimize: error:")
    for w in words:
        assert w in err
    assert not (out / "optimization.json").exists() and not (out / "schedule.json").exists()


@pytest.mark.slow
@pytest.mark.parametrize("cmd", ["trapped-mode", "schedule"])
def test_bad_optimization_inputs_exit_2_with_one_line(tmp_path, capsys, cmd, user_pid):
    text = SPLIT.read_text()
    p = tmp_path / "no_tdb.toml"
    p.write_text(_strip_tdb(text))
    _bad(tmp_path, ["optimize", cmd, str(p)], capsys, "no_tdb.toml", "'tdb'")
    # no actuation handle: the identified controller has no counter-force
    _bad(tmp_path, ["optimize", cmd, str(user_pid), "--actuators", "amb"], capsys,
         "'actuators'", "['tdb']")
    empty = _edited(tmp_path, '[experiment]', '[optimization]\nactuators = []\n\n'
                    '[experiment]', "empty.toml")
    _bad(tmp_path, ["optimize", cmd, str(empty)], capsys, "no actuation handle")
    # a controller that cannot be identified: not an FMU
    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"not a zip")
    ctrl = _edited(tmp_path, 'fmu = "builtin:amb_controller"', f'fmu = "{junk}"', "junk.toml")
    _bad(tmp_path, ["optimize", cmd, str(ctrl)], capsys, "controller", "junk.fmu")
    # an infeasible bound
    _bad(tmp_path, ["optimize", cmd, "fig9", "--max-whirl-amplitude", "1e-6"], capsys,
         "infeasible")


def _strip_tdb(text: str) -> str:
    """The split scenario without its TDB (component, connections, events, outputs)."""
    import tomllib

    import tomli_w

    d = tomllib.loads(text)
    del d["components"]["tdb"], d["events"], d["summary"], d["plots"], d["outputs"]
    d["connections"] = [c for c in d["connections"] if "tdb." not in c["from"] + c["to"]]
    d["initial"] = {k: v for k, v in d["initial"].items() if not k.startswith("tdb.")}
    return tomli_w.dumps(d)


@pytest.mark.slow
@pytest.mark.parametrize("which", ["fig9", "split", "user_pid"])
@pytest.mark.parametrize("cmd", ["trapped-mode", "schedule"])
def test_both_commands_recover_on_every_scenario(tmp_path, which, cmd, user_pid):
    scenario = {"fig9": "fig9", "split": str(SPLIT), "user_pid": str(user_pid)}[which]
    extra = ["--horizon", "0.01", "--intervals", "10", "--segments", "2"] \
        if cmd == "schedule" else []
    assert _main(["optimize", cmd, scenario, "--out", str(tmp_path), "--quiet"] + extra) == 0
    r = json.loads((tmp_path / ("optimization.json" if cmd == "trapped-mode"
                                else "schedule.json")).read_text())
    assert r["verification"]["recovered"] is True and r["verification"]["status"] == "complete"
    assert (r["roles"]["controller_source"] == "identified") == (which == "user_pid")
    if which == "user_pid":
        assert r["identification"]["method"] == "frequency-response"
    assert math.isfinite(r["wall_time_s"])


def test_role_errors_are_component_errors():
    assert issubclass(RoleError, ComponentError)
