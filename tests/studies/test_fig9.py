"""The paper's Fig. 9 scenario end to end: figures within 35 % of the paper's, phase matters."""

import json

import pytest

from rotorcosim.studies.cli import main

PAPER = {"peak_contact_force_N": 4500.0, "mean_contact_force_N": 1650.0,
         "contact_force_4x_amplitude_N": 1000.0}


@pytest.fixture(scope="module")
def fig9(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig9")
    assert main(["run", "--out", str(out), "-q"]) == 0  # the default scenario is fig9
    return json.loads((out / "summary.json").read_text()), out


def test_fig9_summary_keys(fig9):
    s, out = fig9
    assert s["scenario"] == "fig9"
    assert s["unbalance_force_N"] == pytest.approx(3.25 * 1.5e-4 * 1000.0**2)
    for key in ("passive", "active", "algorithm", "step_s", "steps", "wall_time_s"):
        assert key in s
    assert set(PAPER) | {"contact_fraction"} <= set(s["passive"])
    assert {"actuation_start_s", "whirl_amplitude_m", "whirl_phase_rad", "recovered",
            "last_contact_s", "contact_fraction_final"} <= set(s["active"])
    assert s["steps"] == 30000 and s["status"] == "complete"
    for name in ("results.csv", "results.h5", "orbit.png", "contact_force.png"):
        assert (out / name).is_file()


@pytest.mark.parametrize("key", sorted(PAPER))
def test_fig9_figures_within_35_percent_of_the_paper(fig9, key):
    s, _ = fig9
    assert s["passive"][key] == pytest.approx(PAPER[key], rel=0.35)


def test_fig9_sequence(fig9):
    """Bounce then continuous rub before the actuation; contact-free after it."""
    s, _ = fig9
    assert s["passive"]["contact_fraction"] == 1.0  # continuous rub at 0.10-0.15 s
    assert s["active"]["actuation_start_s"] == 0.15
    assert s["active"]["whirl_amplitude_m"] == pytest.approx(0.2 * 5e-4)
    assert s["active"]["recovered"] is True
    assert s["active"]["contact_fraction_final"] == 0.0
    assert 0.15 < s["active"]["last_contact_s"] < 0.25


def test_phase_shifted_whirl_does_not_recover(tmp_path):
    assert main(["run", "fig9_antiphase", "--out", str(tmp_path), "-q"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["active"]["recovered"] is False
    assert s["active"]["contact_fraction_final"] > 0.9
