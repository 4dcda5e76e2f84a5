"""Execute notebooks/drop.ipynb with its small settings."""

import pytest


@pytest.mark.slow
def test_drop_notebook_runs(run_notebook):
    text, figures = run_notebook("drop.ipynb")
    assert "drop: " in text and "drop_backward: " in text
    assert "whirl backward" in text and "energy balance residual" in text
    assert figures == 4
