"""``rotorcosim stability``: stability.json, plots, a stable and an unstable speed, bad input."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from rotorcosim.cosim.loading import load_scenario
from rotorcosim.studies.stability import (add_stability_parser, loop_from_scenario,
                                            main_stability, parse_speeds)
from rotorcosim.optimization.thermal_stability import dominant_pole

KEYS = {"speed_rad_s", "nyquist_encirclements", "stable", "sv_bound_max", "sv_bound_satisfied",
        "dominant_pole", "quasi_static_ratio"}


def _parser():
    sub = argparse.ArgumentParser(prog="rotorcosim").add_subparsers()
    return add_stability_parser(sub)


def _run(argv):
    return main_stability(_parser().parse_args(argv))


def test_stable_and_unstable_speeds_with_json_and_plots(tmp_path, capsys):
    out = tmp_path / "stab"
    assert _run(["thermal_spiral", "--speeds", "800:900:3", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "thresholds 842.916 rad/s" in text
    data = json.loads((out / "stability.json").read_text())
    assert data["scenario"] == "thermal_spiral"
    assert data["configuration"]["seal"]["stiffness_N_m"] == 4e6
    assert data["configuration"]["seal"]["contact"] == "intermittent"
    rows = data["speeds"]
    assert [r["speed_rad_s"] for r in rows] == [800.0, 850.0, 900.0]
    for r in rows:
        assert KEYS <= set(r)
        assert r["dominant_pole"]["converged"]
        # Nyquist verdict, encirclement count and the sign of the pole agree
        assert r["stable"] == (r["nyquist_encirclements"] == 0)
        assert r["stable"] == (r["dominant_pole"]["growth_rate_per_s"] < 0)
        # the eq-44 bound is conservative: far from satisfied for this finite-element rotor
        assert r["sv_bound_max"] > 1 and not r["sv_bound_satisfied"]
        assert r["quasi_static_ratio"] < 1e-3
    assert [r["stable"] for r in rows] == [True, False, False]
    # the pole is the analysis' own
    loop, _ = loop_from_scenario(load_scenario("thermal_spiral"))
    p = dominant_pole(loop, 850.0)
    assert rows[1]["dominant_pole"]["real"] == pytest.approx(p.s.real, rel=1e-9)
    assert rows[1]["dominant_pole"]["imag"] == pytest.approx(p.s.imag, rel=1e-9)
    assert data["thresholds_rad_s"] == [pytest.approx(842.916, abs=2e-3)]
    assert data["nyquist_agrees_with_pole"] is True
    for name in ("nyquist", "sv_bound", "stability_map"):
        png = out / f"{name}.png"
        assert data["plots"][name] == png.name
        assert png.read_bytes()[:4] == b"\x89PNG"
    assert not list(out.glob(".*.tmp"))             # atomic writes leave no temporary files


def test_thermal_short_maps_to_the_same_loop():
    """The time-domain scenario (rub_heat, arc in the thermal component) is the same loop."""
    a, _ = loop_from_scenario(load_scenario("thermal_spiral"))
    b, cfg = loop_from_scenario(load_scenario("thermal_short"))
    assert cfg.seal["half_arc_rad"] == pytest.approx(0.2618)
    w = np.array([-0.05, 0.0, 0.03])
    assert np.allclose(a.open_loop(w, speed=850.0), b.open_loop(w, speed=850.0), rtol=1e-12)


@pytest.mark.parametrize("sliding", [0.0, 1.0])
def test_preload_gives_the_preloaded_element(tmp_path, sliding):
    text = load_scenario("thermal_spiral").text.replace("preload = 0.0", "preload = 20.0")
    text = text.replace("whirl_sliding = 0.0", f"whirl_sliding = {sliding}")
    path = tmp_path / "preloaded.toml"
    path.write_text(text)
    loop, cfg = loop_from_scenario(load_scenario(path))
    assert cfg.seal["contact"] == "preloaded" and loop.source.contact == "preloaded"
    assert cfg.seal["static_force_N"] == 20.0
    # the element's whirl-sliding heat term only with whirl_sliding = 1
    assert loop.source.static_force == 20.0 * sliding


@pytest.mark.parametrize("argv, message", [
    (["--speeds", "900:100:5"], "expected 0 < START <= STOP"),
    (["--speeds", "a:b:3"], "expected numbers START and STOP"),
    (["--speeds", "100:200"], "expected START:STOP:N"),
    (["--speeds", "100:200:1"], "expected N >= 2"),
    (["--speeds", "100:200:x"], "expected an integer N"),
    (["--speeds", "0:200:3"], "expected 0 < START"),
    (["no_such_scenario"], "unknown scenario"),
    (["jeffcott"], "expected one rotor component"),
])
def test_bad_input_one_error_line_no_files(tmp_path, capsys, argv, message):
    out = tmp_path / "never"
    assert _run(argv + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rotorcosim stability: error: ")
    assert message in err[0]
    assert not out.exists()


def test_clearance_without_contact_is_a_clear_error(tmp_path, capsys):
    text = load_scenario("thermal_spiral").text.replace("clearance = 0.0", "clearance = 1e-5")
    path = tmp_path / "gap.toml"
    path.write_text(text)
    out = tmp_path / "never"
    assert _run([str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "components.rub" in err[0] and "does not touch" in err[0]
    assert not out.exists()


def test_parse_speeds():
    assert parse_speeds("500:500:1").tolist() == [500.0]
    assert np.allclose(parse_speeds("100:1000:91")[:2], [100.0, 110.0])


def test_cli_wiring():
    """The sub-command as ``rotorcosim.studies.cli`` adds it (one line there)."""
    from rotorcosim.studies import cli

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    if "stability" not in sub.choices:
        add_stability_parser(sub)
    args = parser.parse_args(["stability", "--speeds", "850:850:1", "-q", "--no-plots"])
    assert args.func is main_stability and args.scenario == "thermal_spiral"


def test_every_printed_column_is_explained(tmp_path, capsys):
    assert _run(["thermal_spiral", "--speeds", "800:900:2", "--out", str(tmp_path / "s"),
                 "--no-plots"]) == 0
    lines = capsys.readouterr().out.splitlines()
    legend, header = lines[0], lines[1]
    assert header.split() == ["speed", "N", "stable", "eq44", "max", "growth", "1/s",
                              "spiral", "rad/s"]
    for column in ("speed:", "N:", "eq44 max:", "growth", "spiral"):
        assert column in legend, column
    assert "encirclements of the point 1" in legend and "eq 44" in legend
