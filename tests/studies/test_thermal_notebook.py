"""Execute notebooks/thermal_bend.ipynb with its small settings."""

import pytest


@pytest.mark.slow
def test_thermal_bend_notebook_runs(run_notebook):
    text, figures = run_notebook("thermal_bend.ipynb")
    assert "thresholds (rad/s):" in text
    assert "Nyquist verdict equals the sign of the growth rate at every speed: True" in text
    assert "N = 1, stable False" in text and "N = 0, stable True" in text
    assert figures >= 8
