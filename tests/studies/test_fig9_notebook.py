"""Execute notebooks/fig9_contact.ipynb with its small settings."""

import pytest


@pytest.mark.slow
def test_fig9_notebook_runs(run_notebook):
    text, figures = run_notebook("fig9_contact.ipynb")
    assert "mean rub force" in text and "recovered" in text
    assert figures == 3
