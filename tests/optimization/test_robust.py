"""Robust actuation: uncertainty sets, the scenario-based NLP, co-simulated margins."""

import argparse
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rotorcosim.models.bearings.tdb import contact_stiffness
from rotorcosim.optimization.actuation import (Actuation, ActuationOptions, assess_actuation,
                                               optimize_actuation)
from rotorcosim.optimization.cli import add_optimize_parser
from rotorcosim.optimization.robust import (RobustInfeasible, optimize_robust,
                                            probe_actuation, probes)
from rotorcosim.optimization.robust_verify import grid_margins
from rotorcosim.optimization.roles import (_values, amb_values, problem_from_scenario,
                                           scenario_roles)
from rotorcosim.optimization.uncertainty import UncertaintyError, uncertainty_set

FIG9 = Path(__file__).parents[2] / "studies" / "scenarios" / "fig9.toml"
QUICK = ActuationOptions(phase_starts=2)


def _scenario(tmp_path, table: str, name: str = "fig9_unc.toml") -> Path:
    text = FIG9.read_text().replace("[summary]", f"[optimization.uncertainty]\n{table}\n\n"
                                                 f"[summary]")
    path = tmp_path / name
    path.write_text(text)
    return path


def _main(argv):
    p = argparse.ArgumentParser(prog="rotorcosim")
    add_optimize_parser(p.add_subparsers(dest="command"))
    args = p.parse_args(argv)
    return args.func(args)


# -- uncertainty sets ------------------------------------------------------------------------
def test_the_variants_are_the_product_with_the_start_phase_fastest(tmp_path):
    path = _scenario(tmp_path, '"amb.pole_model" = ["independent", "horseshoe"]\n'
                               '"tdb.contact_stiffness" = { factors = [0.5, 2.0] }\n'
                               'start_phases = 2')
    u = uncertainty_set(path)
    assert [v.name for v in u.variants][:3] == [
        "amb.pole_model=independent tdb.contact_stiffness=x0.5 start=0deg",
        "amb.pole_model=independent tdb.contact_stiffness=x0.5 start=180deg",
        "amb.pole_model=independent tdb.contact_stiffness=x2 start=0deg"]
    assert len(u.variants) == 8 and len(u.models) == 4
    k0 = contact_stiffness(_values(uncertainty_set(FIG9).variants[0].scenario, "tdb"))
    for v in u.variants:
        scn = v.scenario
        pole = v.settings["amb.pole_model"]
        assert scn.components["amb"].build["pole_model"] == pole
        factor = float(v.settings["tdb.contact_stiffness"][1:])
        assert contact_stiffness(_values(scn, "tdb")) == pytest.approx(factor * k0, rel=1e-12)
        t_act = [ev.time for ev in scn.events if "tdb.whirl_amplitude" in ev.values]
        half = round(math.pi / 1000.0 / 1e-5) * 1e-5          # half a revolution, on the grid
        assert t_act == [pytest.approx(0.15 + v.start_phase * half, abs=1e-12)]
    ap = problem_from_scenario(u.variants[-1].scenario)
    assert ap.contact.stiffness == pytest.approx(2.0 * k0, rel=1e-12)
    assert amb_values(scenario_roles(u.variants[-1].scenario))[1] == "horseshoe"
    first = problem_from_scenario(u.variants[0].scenario)     # independent: another AMB model
    assert abs(ap.amb.dynamic_stiffness - first.amb.dynamic_stiffness) > \
        1e-3 * abs(first.amb.dynamic_stiffness)


def test_values_and_ranges_of_a_parameter(tmp_path):
    u = uncertainty_set(_scenario(tmp_path, '"tdb.friction_coefficient" = '
                                            '{ values = "0.04:0.06:3" }\n'
                                            '"rotor.unbalance_eccentricity" = '
                                            '{ factors = [0.8] }'))
    mus = [problem_from_scenario(v.scenario).problem.mu for v in u.variants]
    es = [problem_from_scenario(v.scenario).problem.e for v in u.variants]
    assert mus == pytest.approx([0.04, 0.05, 0.06]) and es == pytest.approx([0.8 * 1.5e-4] * 3)


def test_an_explicit_list_of_variants(tmp_path):
    u = uncertainty_set(_scenario(tmp_path, 'variants = [\n'
                                            '  { "amb.pole_model" = "horseshoe", '
                                            '"tdb.contact_stiffness" = { factor = 2.0 } },\n'
                                            '  { "tdb.friction_coefficient" = { value = 0.08 } }]'))
    assert [v.name for v in u.variants] == [
        "amb.pole_model=horseshoe tdb.contact_stiffness=x2", "tdb.friction_coefficient=0.08"]
    assert u.keys == ("amb.pole_model", "tdb.contact_stiffness", "tdb.friction_coefficient")
    a, b = (v.scenario for v in u.variants)
    assert a.components["amb"].build["pole_model"] == "horseshoe"
    assert b.components["amb"].build["pole_model"] == "independent"     # the scenario's own
    assert problem_from_scenario(b).problem.mu == 0.08
    assert problem_from_scenario(a).problem.mu == 0.05


@pytest.mark.parametrize("table, words", [
    ('"rotr.speed" = { factors = [1.0] }', ["rotr.speed", "expected a component", "'rotr'"]),
    ('"tdb.stiffnes" = { factors = [1.0] }', ["tdb.stiffnes", "expected a parameter",
                                              "'stiffnes'"]),
    ('"amb.pole_model" = ["independent", "bogus"]', ["amb.pole_model", "'bogus'"]),
    ('"tdb.contact_stiffness" = { factors = [0.5, -1.0] }', ["tdb.contact_stiffness",
                                                             "values > 0", "-1.0"]),
    ('"tdb.contact_stiffness" = { values = [1e10] }', ["tdb.contact_stiffness",
                                                       "expected factors"]),
    ('"tdb.friction_coefficient" = { values = "1:2" }', ["tdb.friction_coefficient",
                                                         "START:STOP:N", "'1:2'"]),
    ('"tdb.friction_coefficient" = [0.1]', ["tdb.friction_coefficient", "model option"]),
    ("start_phases = 0", ["start_phases", "integer >= 1", "found 0"]),
    ("variants = []", ["variants", "non-empty array of tables"]),
    ('"amb.pole_model" = ["coupled"]\nvariants = [{ "amb.pole_model" = "horseshoe" }]',
     ["variants", "found both", "amb.pole_model"]),
    ('variants = [{ "tdb.friction_coefficient" = [0.1] }]',
     ["variants[0].tdb.friction_coefficient", "{ factor = x }"]),
])
def test_bad_tables_give_one_line_naming_the_key(tmp_path, table, words):
    with pytest.raises(UncertaintyError) as exc:
        uncertainty_set(_scenario(tmp_path, table))
    msg = str(exc.value)
    assert "\n" not in msg and "fig9_unc.toml: [optimization.uncertainty]" in msg
    for w in words:
        assert w in msg


# -- probes and margins ----------------------------------------------------------------------
def test_a_probe_scales_and_turns_both_actuators():
    a = Actuation(6e-5, 3.0, 120.0, -1.0)
    for s, d in probes(1.25, 40.0):
        p = Actuation.from_vector(probe_actuation(a.vector(), s, d))
        assert p.whirl_amplitude == pytest.approx(s * 6e-5, rel=1e-12)
        assert p.counter_force == pytest.approx(s * 120.0, rel=1e-12)
        assert math.remainder(p.whirl_phase - 3.0 - d, 2 * math.pi) == pytest.approx(0, abs=1e-12)
        assert math.remainder(p.counter_phase + 1.0 - d, 2 * math.pi) == \
            pytest.approx(0, abs=1e-12)
    assert probes(1.0, 0.0) == ((1.0, 0.0),)
    with pytest.raises(Exception, match="margin"):
        probes(0.9, 30.0)


def test_grid_margins_walk_from_the_answer():
    f = [0.6, 0.7, 0.8, 0.9, 1.0]
    d = [-20.0, -10.0, 0.0, 10.0, 20.0]
    rec = np.array([[1, 1, 1, 1, 1],      # 0.6 recovers but 0.7 does not: not contiguous
                    [0, 0, 0, 0, 0],
                    [0, 1, 1, 0, 0],
                    [0, 1, 1, 1, 0],
                    [0, 1, 1, 1, np.nan]], float)
    last = np.full((5, 5), 0.17)
    m = grid_margins("v", f, d, rec, last, 200.0, failed=1)
    assert m.recovered and m.last_contact_s == 0.17 and m.failed_points == 1
    assert m.amplitude_margin == pytest.approx(1 / 0.8) and not m.amplitude_margin_at_grid_edge
    assert m.phase_window_deg == (190.0, 210.0) and not m.phase_window_at_grid_edge
    rec[4, 2] = 0
    m = grid_margins("v", f, d, rec, last, 200.0)
    assert not m.recovered and m.amplitude_margin is None and m.phase_window_deg is None


# -- the NLP ---------------------------------------------------------------------------------
def test_one_model_without_margins_is_the_single_model_optimum():
    ap = problem_from_scenario(FIG9)
    nominal = optimize_actuation(ap, options=QUICK)
    r = optimize_robust([("nominal", ap)], margin=1.0, phase_window_deg=0.0, options=QUICK)
    assert r.actuation.whirl_amplitude == pytest.approx(nominal.actuation.whirl_amplitude,
                                                        rel=1e-6)
    assert r.actuation.whirl_phase == pytest.approx(nominal.actuation.whirl_phase, abs=1e-6)
    assert r.blocks == 1 and r.predicted_recovery


@pytest.mark.slow
def test_the_margins_are_imposed_in_every_model(tmp_path):
    u = uncertainty_set(_scenario(tmp_path, '"amb.pole_model" = ["independent", "horseshoe"]'))
    models = [(v.name, problem_from_scenario(v.scenario)) for v in u.models]
    r = optimize_robust(models, margin=1.2, phase_window_deg=30.0, options=QUICK)
    a = r.actuation
    assert r.blocks == 8 and 0 < a.whirl_amplitude <= 1e-4
    for name, ap in models:           # checked again here, not from the result's own checks
        for s, d in [(1.0, 0.0), (1 / 1.2, 0.0), (1.0, math.radians(-15)),
                     (1.0, math.radians(15))]:
            probe = Actuation(s * a.whirl_amplitude, a.whirl_phase + d)
            assert assess_actuation(ap, probe).recovers, (name, s, d)
        alone = optimize_actuation(ap, options=QUICK).actuation.whirl_amplitude
        assert a.whirl_amplitude > 1.15 * alone      # the margin costs amplitude


@pytest.mark.slow
def test_an_uncoverable_variant_is_named(tmp_path):
    from rotorcosim.optimization.actuation import ActuationLimits

    u = uncertainty_set(_scenario(tmp_path, '"amb.pole_model" = ["independent", "horseshoe"]'))
    lim = ActuationLimits(stroke=6.5e-5)      # the independent model needs 61 um, horseshoe more
    models = [(v.name, problem_from_scenario(v.scenario, limits=lim)) for v in u.models]
    with pytest.raises(RobustInfeasible) as exc:
        optimize_robust(models, margin=1.0, phase_window_deg=0.0, options=QUICK)
    msg = str(exc.value)
    assert "\n" not in msg and "'amb.pole_model=horseshoe' cannot be covered" in msg
    assert "6.5e-05 m" in msg


def test_bad_robust_options_exit_2_with_one_line(tmp_path, capsys):
    rc = _main(["optimize", "trapped-mode", "--out", str(tmp_path), "--robust",
                "--robust-margin", "0.8"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "robust margin" in err[0] and "0.8" in err[0]
    rc = _main(["optimize", "trapped-mode", "--out", str(tmp_path), "--robust",
                "--robust-phases=-10:10"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and "--robust-phases" in err[-1] and "START:STOP:N" in err[-1]
    assert not (tmp_path / "optimization.json").exists()


# -- the command, co-simulated ---------------------------------------------------------------
@pytest.mark.slow
def test_robust_command_reports_margins_per_variant(tmp_path):
    path = _scenario(tmp_path, '"amb.pole_model" = ["independent", "horseshoe"]')
    out = tmp_path / "out"
    rc = _main(["optimize", "trapped-mode", str(path), "--out", str(out), "--quiet",
                "--robust", "--robust-margin", "1.1", "--robust-phase-window", "10",
                "--robust-amplitudes", "0.8,0.9", "--robust-phases=-10,10",
                "--workers", "2"])
    r = json.loads((out / "optimization.json").read_text())
    rob = r["robustness"]
    assert r["actuation"]["predicted_recovery"] is True          # the nominal answer is kept
    assert rob["grid"] == {"amplitude_factors": [0.8, 0.9, 1.0],
                           "phase_offsets_deg": [-10.0, 0.0, 10.0]}
    names = [v["name"] for v in rob["variants"]]
    assert names == ["amb.pole_model=independent", "amb.pole_model=horseshoe"]
    assert rc == (0 if rob["all_recovered"] else 1)
    a = rob["actuation"]
    text = (out / "robust.toml").read_text()
    ev = tomllib.loads(text)["events"][0]["set"]
    assert ev["tdb.whirl_amplitude"] == a["tdb_whirl_amplitude_m"]
    for v in rob["variants"]:
        assert set(v) >= {"name", "recovered", "last_contact_s", "amplitude_margin",
                          "phase_window_deg"}
        assert (out / v["heat_map"]).stat().st_size > 1000
        rows = (out / "sweeps" / Path(v["heat_map"]).stem / "sweep.csv").read_text()
        assert rows.count("\n") == 1 + 9
        if v["recovered"]:
            lo, hi = v["phase_window_deg"]
            assert lo <= math.degrees(a["tdb_whirl_phase_rad"]) <= hi
            assert v["amplitude_margin"] in (1.0, 1 / 0.9, 1 / 0.8)
    # the variant's point (1, 0) is the co-simulation of robust.toml with that pole model
    from rotorcosim.optimization.verify import verify_actuation

    u = uncertainty_set(path)
    act = Actuation(a["tdb_whirl_amplitude_m"], a["tdb_whirl_phase_rad"])
    direct = verify_actuation(act, u.variants[1].scenario)
    assert direct.recovered == rob["variants"][1]["recovered"]
    assert direct.last_contact_s == pytest.approx(rob["variants"][1]["last_contact_s"],
                                                  abs=1e-12)


@pytest.mark.slow
def test_an_uncoverable_set_exits_2_naming_the_variant(tmp_path, capsys):
    path = _scenario(tmp_path, '"amb.pole_model" = ["independent", "horseshoe"]')
    rc = _main(["optimize", "trapped-mode", str(path), "--out", str(tmp_path / "out"),
                "--quiet", "--robust", "--robust-margin", "1", "--robust-phase-window", "0",
                "--max-whirl-amplitude", "6.5e-5"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert "variant 'amb.pole_model=horseshoe' cannot be covered" in err[0]
    assert "whirl amplitude <= 6.5e-05 m" in err[0]
    assert not (tmp_path / "out" / "optimization.json").exists()


@pytest.mark.slow
def test_start_phases_share_a_model_and_are_each_co_simulated(tmp_path):
    from rotorcosim.optimization.robust_verify import RobustSettings, robust_section

    path = _scenario(tmp_path, '"amb.pole_model" = ["independent"]\nstart_phases = 2')
    roles = scenario_roles(path)
    sec, act = robust_section(roles, "tdb", RobustSettings(1.0, 0.0, (1.0,), (0.0,), 0),
                              amb_model="describing-function", out_dir=tmp_path / "out")
    assert sec["optimizer"]["blocks"] == 1 and len(sec["predicted"]) == 1
    assert [v["name"] for v in sec["variants"]] == [
        "amb.pole_model=independent start=0deg", "amb.pole_model=independent start=180deg"]
    csv = (tmp_path / "out" / "sweeps" / "amb.pole_model=independent_start=180deg" /
           "sweep.json").read_text()
    assert "time = 0.15314" in json.loads(csv)["scenario_text"]
    lc = [v["last_contact_s"] for v in sec["variants"]]
    assert lc[0] != lc[1]            # another start state, another run
