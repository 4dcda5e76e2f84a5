"""Execute notebooks/rotor_table1.ipynb with its small settings."""

import pytest


@pytest.mark.slow
def test_rotor_table1_notebook_runs(run_notebook):
    text, figures = run_notebook("rotor_table1.ipynb")
    assert "first free-free bending frequency" in text
    assert "critical speed" in text
    assert figures >= 4
