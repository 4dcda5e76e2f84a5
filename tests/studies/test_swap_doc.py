"""docs/swap.md: its port tables are the components' own, and its worked example runs.

The generated section must equal :func:`rotorcosim.studies.swap_doc.generated_section`
(regenerate with ``python -m rotorcosim.studies.swap_doc docs/swap.md``); the figures
of the worked-example table are those of the runs (rounded to the newton, as printed).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from rotorcosim.cosim.run import run_scenario
from rotorcosim.studies.swap_doc import BEGIN, END, generated_section

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "swap.md"
EXAMPLE = ROOT / "docs" / "examples" / "swap_controller.toml"


def _table_rows():
    """``{system cell: [peak, mean, 4x, fraction]}`` of the worked-example table."""
    rows = {}
    for line in DOC.read_text().splitlines():
        m = re.match(r"^\| (.+?) \| (\d+) N \| (\d+) N \| (\d+) N \| ([\d.]+) \|$", line)
        if m:
            rows[m.group(1)] = [float(g) for g in m.groups()[1:]]
    return rows


def _figures(res):
    p = res.summary["passive"]
    return [round(p["peak_contact_force_N"]), round(p["mean_contact_force_N"]),
            round(p["contact_force_4x_amplitude_N"]), p["contact_fraction"]]


def test_generated_tables_match_the_components():
    text = DOC.read_text()
    section = BEGIN + text.split(BEGIN, 1)[1].split(END, 1)[0] + END
    assert section == generated_section()
    assert "| input | `x_meas` | m | measured rotor displacement, x |" in section
    assert "| output | `ix_ref` | A | control-current demand, x |" in section
    assert "sample period | 0.0001 s (10000 Hz)" in section


def test_readme_links_the_page():
    assert "docs/swap.md" in (ROOT / "README.md").read_text()


@pytest.mark.parametrize("label, edit", [
    ("controller + actuator (the example)", None),
    ("the same without the sensor lag (`sensor_bandwidth = 1.0e6`)",
     ('fmu = "builtin:amb_controller"\n',
      'fmu = "builtin:amb_controller"\nparameters = { sensor_bandwidth = 1.0e6 }\n')),
])
def test_worked_example_gives_the_figures_of_the_page(tmp_path, label, edit):
    path = EXAMPLE
    if edit is not None:
        text = EXAMPLE.read_text()
        assert edit[0] in text
        path = tmp_path / "variant.toml"
        path.write_text(text.replace(edit[0], edit[1], 1))
    res = run_scenario(path, out_dir=tmp_path / "out", quiet=True, plots=False)
    assert not res.partial, res.error
    assert _figures(res) == _table_rows()[label]


def test_builtin_amb_row_is_the_fig9_run(tmp_path):
    res = run_scenario("fig9", out_dir=tmp_path / "fig9", quiet=True, plots=False)
    assert _figures(res) == _table_rows()["`builtin:amb` (`rotorcosim run fig9`)"]
