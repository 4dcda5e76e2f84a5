"""``rotorcosim optimize trapped-mode`` / ``schedule``: files, JSON content, exit codes."""

import argparse
import json
import tomllib

import pytest

from rotorcosim.cosim.scenario import parse_scenario
from rotorcosim.optimization.cli import add_optimize_parser


def _main(argv):
    p = argparse.ArgumentParser(prog="rotorcosim")
    add_optimize_parser(p.add_subparsers(dest="command"))
    args = p.parse_args(argv)
    return args.func(args)


@pytest.mark.slow
def test_trapped_mode_writes_the_report_and_the_verified_scenario(tmp_path):
    assert _main(["optimize", "trapped-mode", "--out", str(tmp_path)]) == 0
    r = json.loads((tmp_path / "optimization.json").read_text())
    assert r["scenario"] == "fig9" and r["command"] == "trapped-mode"
    names = {(m["variant"], m["amb"], m["name"]): m for m in r["rub_modes"]}
    c1 = names[("paper-eq52", "ideal", "C1")]
    assert c1["contact_force_N"] == pytest.approx(1955.0, rel=0.01) and c1["trapped"] is True
    assert abs(c1["phase_lag_deg"] - 38.8) <= 0.5
    c2 = names[("paper-eq52", "ideal", "C2")]
    assert c2["contact_force_N"] == pytest.approx(1121.0, rel=0.01) and c2["trapped"] is False
    assert names[("paper-eq52-rigid", "ideal", "C1")]["contact_force_N"] == \
        pytest.approx(1871.7, abs=0.1)
    assert names[("refined", "describing-function", "C1")]["trapped"] is True
    for m in r["rub_modes"]:
        assert set(m) >= {"name", "variant", "contact_force_N", "phase_lag_deg", "trapped"}
        assert m["variant"] in ("paper-eq52", "paper-eq52-rigid", "refined")
    assert r["bounce_modes"] == []  # Table 1 (mu = 0.05): none
    a = r["actuation"]
    assert set(a) >= {"tdb_whirl_amplitude_m", "tdb_whirl_phase_rad", "amb_counter_force_N",
                      "amb_counter_phase_rad"}
    assert 0 < a["tdb_whirl_amplitude_m"] <= 1e-4 and a["amb_counter_force_N"] == 0.0
    assert a["predicted_recovery"] is True
    v = r["verification"]
    assert v["recovered"] is True and v["status"] == "complete"
    assert 0.15 < v["last_contact_s"] < 0.25
    starts = r["optimizer"]["starts"]
    assert starts and all({"return_status", "iterations", "wall_time_s"} <= set(s)
                          for s in starts)
    assert r["wall_time_s"] > r["optimizer"]["wall_time_s"] > 0
    text = (tmp_path / "optimized.toml").read_text()
    parse_scenario(text)
    ev = tomllib.loads(text)["events"][0]
    assert ev["time"] == 0.15
    assert ev["set"]["tdb.whirl_amplitude"] == a["tdb_whirl_amplitude_m"]


@pytest.mark.slow
def test_schedule_writes_the_report(tmp_path):
    rc = _main(["optimize", "schedule", "--out", str(tmp_path), "--horizon", "0.01",
                "--intervals", "10", "--segments", "2"])
    assert rc == 0
    r = json.loads((tmp_path / "schedule.json").read_text())
    s = r["schedule"]
    assert len(s["whirl_amplitudes_m"]) == 2 and s["decision_time_s"] == 0.15
    assert r["formulation"]["substeps"] == 50  # 2e-5 s steps
    assert r["prediction"]["contact_impulse_Ns"] < r["prediction"]["passive_impulse_Ns"]
    assert r["verification"]["recovered"] is True
    assert r["verification"]["contact_impulse_horizon_Ns"] > 0
    assert (tmp_path / "optimized.toml").is_file()


def test_bad_input_exits_with_2(tmp_path, capsys):
    assert _main(["optimize", "trapped-mode", str(tmp_path / "missing.toml"),
                  "--out", str(tmp_path)]) == 2
    assert "missing.toml" in capsys.readouterr().err
    assert _main(["optimize"]) == 2
    assert not (tmp_path / "optimization.json").exists()
