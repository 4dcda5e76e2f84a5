"""Execute notebooks/trapped_modes.ipynb with its small settings."""

import pytest


@pytest.mark.slow
def test_trapped_modes_notebook_runs(run_notebook):
    text, figures = run_notebook("trapped_modes.ipynb")
    assert "co-simulated recovered=True" in text and "agreement" in text
    assert "contact impulse over the horizon" in text
    # the bounce section: none at Table 1; at the check case B1 kept, B2-B4 left
    assert "Table 1 bounce orbits: ()" in text
    assert "B1: predicted trapped" in text and "co-simulation stays on it" in text
    assert text.count("co-simulation leaves it") == 3
    assert "contact-free after" in text and "still bouncing at the end" in text
    assert figures == 7
