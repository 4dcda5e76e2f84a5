"""Scenario validation: one-line errors naming file and key, and no result files written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from rotorcosim.cosim.run import run_scenario
from rotorcosim.cosim.loading import builtin_scenarios, load_scenario
from rotorcosim.cosim.scenario import ScenarioError, parse_scenario
from mock_slave import MockSlave

BASE = """
[experiment]
stop_time = 0.3
step = 1e-5
algorithm = "gauss-seidel"

[components.rotor]
fmu = "builtin:jeffcott"
parameters = { e = 1.5e-4 }

[components.load]
fmu = "builtin:jeffcott"

[[connections]]
from = "rotor.x"
to = "load.fx"
factor = -1e3

[outputs]
variables = ["rotor.x", "load.x"]
interval = 1e-3
"""


def write(tmp_path: Path, text: str, name="scenario.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def expect_error(tmp_path, text, pattern, *, resolver=None):
    """Run the scenario, expect a one-line ScenarioError matching ``pattern``, no files."""
    path = write(tmp_path, text)
    out = tmp_path / "out"
    with pytest.raises(ScenarioError) as ei:
        run_scenario(path, out_dir=out, quiet=True, fmu_resolver=resolver)
    msg = str(ei.value)
    assert "\n" not in msg, msg
    assert msg.startswith(str(path) + ": "), msg
    assert re.search(pattern, msg), msg
    assert not out.exists(), "a bad scenario must not create result files"
    return msg


# -- structural errors (no FMU needed) --------------------------------------------------

@pytest.mark.parametrize("old, new, pattern", [
    ("step = 1e-5", "step = -1e-5", r"experiment\.step: expected a positive time, found -1e-05"),
    ("step = 1e-5", "step = 0", r"experiment\.step: expected a positive time"),
    ("step = 1e-5", "step = 1e-5\nsolver = 'x'", r"experiment\.solver: unknown key"),
    ('algorithm = "gauss-seidel"', 'algorithm = "newton"',
     r"experiment\.algorithm: expected one of \['gauss-seidel', 'jacobi'\], found 'newton'"),
    ("stop_time = 0.3", "stop_time = 0.300005",
     r"experiment\.stop_time: expected a whole number of steps"),
    ('fmu = "builtin:jeffcott"\nparameters', 'fmu = "builtin:jeffcott"\nstep_ratio = 0\nparameters',
     r"components\.rotor\.step_ratio: expected an integer >= 1, found 0"),
    ('to = "load.fx"', 'to = "lod.fx"', r"connections\[0\]\.to: unknown component 'lod'"),
    ('from = "rotor.x"', 'from = "rotor"', r"connections\[0\]\.from: expected 'component\.variable'"),
    ("interval = 1e-3", "interval = 1.5e-5", r"outputs\.interval: expected a whole number of steps"),
    ("[outputs]", "[output]", r"output: unknown key"),
])
def test_structural_errors(tmp_path, old, new, pattern):
    assert old in BASE
    expect_error(tmp_path, BASE.replace(old, new, 1), pattern)


def test_event_after_stop_time(tmp_path):
    text = BASE + '\n[[events]]\ntime = 0.35\nset = { "rotor.e" = 1e-4 }\n'
    expect_error(tmp_path, text, r"events\[0\]\.time: expected a time <= stop_time = 0\.3, "
                                 r"found 0\.35")


def test_event_between_communication_points(tmp_path):
    text = BASE + '\n[[events]]\ntime = 0.150003\nset = { "rotor.e" = 1e-4 }\n'
    expect_error(tmp_path, text, r"events\[0\]\.time: expected a communication point")


def test_event_on_unknown_component(tmp_path):
    text = BASE + '\n[[events]]\ntime = 0.15\nset = { "tdb.whirl_phase" = 1.2 }\n'
    expect_error(tmp_path, text, r"events\[0\]\.set\.\"tdb\.whirl_phase\": unknown component "
                                 r"'tdb'")


def test_unknown_event_key(tmp_path):
    text = BASE + '\n[[events]]\ntime = 0.15\nvalue = { "rotor.e" = 1e-4 }\n'
    expect_error(tmp_path, text, r"events\[0\]\.value: unknown key")


def test_not_toml(tmp_path):
    expect_error(tmp_path, BASE + "\n[[connections]\n", r"not valid TOML")


def test_missing_scenario_file(tmp_path):
    with pytest.raises(ScenarioError, match="scenario file not found"):
        run_scenario(tmp_path / "nope.toml", out_dir=tmp_path / "out", quiet=True)
    assert not (tmp_path / "out").exists()


def test_unknown_builtin_scenario():
    with pytest.raises(ScenarioError, match=r"unknown scenario.*'jeffcott'"):
        load_scenario("no_such_scenario")


def test_builtin_scenarios_parse():
    assert "jeffcott" in builtin_scenarios()
    for name in builtin_scenarios():
        scn = load_scenario(name)
        assert scn.name == name


# -- errors found against the FMUs --------------------------------------------------------

def test_missing_fmu_file(tmp_path):
    text = BASE.replace('fmu = "builtin:jeffcott"\n\n', 'fmu = "models/load.fmu"\n\n', 1)
    assert "models/load.fmu" in text
    expect_error(tmp_path, text, r"components\.load\.fmu: FMU file 'models/load\.fmu' not found")


def test_unknown_builtin_component(tmp_path):
    text = BASE.replace('fmu = "builtin:jeffcott"\n\n', 'fmu = "builtin:no_such_model"\n\n', 1)
    expect_error(tmp_path, text, r"components\.load\.fmu: .*no_such_model")


def test_unknown_variable_in_connection(tmp_path):
    msg = expect_error(tmp_path, BASE.replace('to = "load.fx"', 'to = "load.fz"'),
                       r"connection rotor\.x -> load\.fz: component load .* has no variable 'fz'")
    assert "did you mean" in msg and "'fx'" in msg


def test_unit_mismatch(tmp_path):
    expect_error(tmp_path, BASE.replace("factor = -1e3\n", ""),
                 r"connection rotor\.x -> load\.fx: unit 'm' does not match 'N'")


def test_causality_mismatch(tmp_path):
    text = BASE.replace('from = "rotor.x"', 'from = "rotor.fx"')
    expect_error(tmp_path, text, r"connection rotor\.fx -> load\.fx: rotor\.fx has causality "
                                 r"'input', expected 'output'")


def test_input_driven_twice(tmp_path):
    text = BASE + '\n[[connections]]\nfrom = "rotor.y"\nto = "load.fx"\nfactor = 1.0\n'
    expect_error(tmp_path, text, r"connection rotor\.y -> load\.fx: input load\.fx is already "
                                 r"driven by rotor\.x")


def test_unknown_parameter(tmp_path):
    text = BASE.replace("parameters = { e = 1.5e-4 }", "parameters = { eccentricity = 1.5e-4 }")
    expect_error(tmp_path, text, r"components\.rotor\.parameters\.eccentricity: component rotor "
                                 r".* has no parameter 'eccentricity'")


def test_parameter_out_of_bounds(tmp_path):
    text = BASE.replace("parameters = { e = 1.5e-4 }", "parameters = { m = -1.0 }")
    expect_error(tmp_path, text, r"components\.rotor\.parameters\.m: rotor\.m: expected a value "
                                 r"in \[1e-09, 1000000000\.0\] kg, found -1\.0")


def test_event_on_fixed_parameter(tmp_path):
    text = BASE + '\n[[events]]\ntime = 0.15\nset = { "rotor.k" = 1e5 }\n'
    expect_error(tmp_path, text, r"events\[0\]\.set\.\"rotor\.k\": rotor\.k is a parameter with "
                                 r"variability 'fixed'")


def test_unknown_output_variable(tmp_path):
    text = BASE.replace('variables = ["rotor.x", "load.x"]', 'variables = ["rotor.x", "load.q"]')
    expect_error(tmp_path, text, r"outputs\.variables\[1\]: component load .* has no variable 'q'")


def test_initial_value_of_connected_input(tmp_path):
    text = BASE + '\n[initial]\n"load.fx" = 1.0\n'
    expect_error(tmp_path, text, r'initial\."load\.fx": load\.fx is driven by connection')


def test_algebraic_loop_in_a_scenario(tmp_path):
    text = """
[experiment]
stop_time = 1.0
step = 0.1
[components.a]
fmu = "builtin:gain"
[components.b]
fmu = "builtin:gain"
[[connections]]
from = "a.y"
to = "b.u"
[[connections]]
from = "b.y"
to = "a.u"
"""

    def resolver(name):
        return MockSlave(name, inputs=["u"], outputs=["y"], feedthrough={"y": ["u"]})
    expect_error(tmp_path, text, r"connections: algebraic loop through direct-feedthrough "
                                 r"outputs: a\.y -> b\.u -> b\.y -> a\.u -> a\.y",
                 resolver=resolver)


def test_swapping_an_fmu_is_a_one_line_change(tmp_path):
    """Replace builtin:jeffcott by the FMU file it builds to: same ports, same results."""
    from rotorcosim.fmus import build_fmu
    from rotorcosim.models.jeffcott import jeffcott

    fmu = build_fmu(jeffcott(), tmp_path / "fmus")
    a = run_scenario(write(tmp_path, BASE.replace("0.3", "0.02"), "a.toml"),
                     out_dir=tmp_path / "a", quiet=True)
    swapped = BASE.replace("0.3", "0.02").replace('fmu = "builtin:jeffcott"\n\n',
                                                    'fmu = "fmus/jeffcott.fmu"\n\n', 1)
    b = run_scenario(write(tmp_path, swapped, "b.toml"), out_dir=tmp_path / "b", quiet=True)
    assert fmu.exists()
    assert (a.results.values == b.results.values).all()
    assert b.summary["fmus"]["load"]["source"].endswith("fmus/jeffcott.fmu")


def test_every_scenario_key_is_documented():
    from rotorcosim.cosim import scenario as sc

    doc = (Path(__file__).parents[2] / "docs" / "scenario.md").read_text()
    for group in (sc._TOP, sc._EXPERIMENT, sc._COMPONENT, sc._CONNECTION, sc._EVENT,
                  sc._OUTPUTS, sc._SUMMARY, sc._PLOTS):
        for key in group:
            assert f"`{key}`" in doc, f"scenario key {key!r} is not documented"


def test_parse_example_from_the_docs():
    """The full example in docs/scenario.md parses."""
    doc = (Path(__file__).parents[2] / "docs" / "scenario.md").read_text()
    block = doc.split("```toml", 1)[1].split("```", 1)[0]
    scn = parse_scenario(block, origin="docs/scenario.md")
    assert scn.experiment.n_steps == 30000
    assert scn.events[0].time == 0.15
