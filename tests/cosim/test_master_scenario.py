"""Scenario keys of the master options: parsing, consistency errors, algorithm objects, runs."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from rotorcosim.cosim.master.adaptive import Adaptive
from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi
from rotorcosim.cosim.master.factory import algorithm_from_spec
from rotorcosim.cosim.master.coupling import IQNILS, Aitken, FixedPoint, Iterative
from rotorcosim.cosim.run import run_scenario
from rotorcosim.cosim.scenario import ScenarioError, parse_scenario

BASE = """
[experiment]
stop_time = 0.01
step = 1e-4
{experiment}

[components.rotor]
fmu = "builtin:jeffcott"

[components.load]
fmu = "builtin:jeffcott"
{ratio}

[[connections]]
from = "rotor.x"
to = "load.fx"
factor = -1e5

[[connections]]
from = "load.x"
to = "rotor.fx"
factor = -1e5

[outputs]
variables = ["rotor.x", "load.x"]
{outputs}
"""


def text(experiment="", ratio="", outputs=""):
    return BASE.format(experiment=experiment, ratio=ratio, outputs=outputs)


def parse(**kw):
    return parse_scenario(text(**kw), origin="s.toml")


def test_defaults_keep_the_plain_fixed_step_master():
    ex = parse().experiment
    assert (ex.extrapolation, ex.coupling, ex.adaptive, ex.parallel) == (None, "explicit",
                                                                         False, False)
    alg = algorithm_from_spec(ex)
    assert type(alg) is GaussSeidel and alg.extrapolation == "none"
    # iterative coupling and adaptive steps default to the linear predictor
    for extra in ('coupling = "iqn-ils"', "adaptive = true"):
        alg = algorithm_from_spec(parse(experiment=f'algorithm = "jacobi"\n{extra}').experiment)
        assert alg.extrapolation == "linear"
    alg = algorithm_from_spec(parse(experiment='algorithm = "jacobi"\nadaptive = true\n'
                                               'extrapolation = "none"').experiment)
    assert alg.extrapolation == "none"


@pytest.mark.parametrize("experiment,cls,check", [
    ('algorithm = "jacobi"\nextrapolation = "linear"\nparallel = true\nthreads = 2', Jacobi,
     lambda a: a.extrapolation == "linear" and a.parallel and a.threads == 2),
    ('extrapolation = "linear"', GaussSeidel, lambda a: a.extrapolation == "linear"),
    ('algorithm = "jacobi"\ncoupling = "iqn-ils"\nreuse = 2\ntolerance = 1e-9\niterations = 12',
     Iterative, lambda a: isinstance(a.coupling, IQNILS) and a.coupling.reuse == 2
     and a.tolerance == 1e-9 and a.max_iterations == 12),
    ('algorithm = "jacobi"\ncoupling = "aitken"\nrelaxation = 0.25', Iterative,
     lambda a: isinstance(a.coupling, Aitken) and a.coupling.initial_relaxation == 0.25),
    ('algorithm = "jacobi"\ncoupling = "fixed-point"', Iterative,
     lambda a: isinstance(a.coupling, FixedPoint) and a.coupling.relaxation == 1.0),
    ('algorithm = "jacobi"\nadaptive = true\nmin_step = 1e-7\nmax_step = 1e-3\n'
     'error_tolerance = 1e-5\nindicators = ["rotor.x"]\nnominal = { "rotor.x" = 1e-4 }',
     Adaptive, lambda a: a.min_ticks == 100 and a.max_ticks == 1_000_000
     and a.error_tolerance == 1e-5 and a.indicators == ("rotor.x",) and a.coupling is None
     and a.nominal == {"rotor.x": 1e-4}),
    ('algorithm = "jacobi"\nadaptive = true\ncoupling = "iqn-ils"', Adaptive,
     lambda a: isinstance(a.coupling, IQNILS)),
])
def test_keys_build_the_algorithm(experiment, cls, check):
    alg = algorithm_from_spec(parse(experiment=experiment).experiment)
    assert type(alg) is cls
    assert check(alg), alg.options()


@pytest.mark.parametrize("experiment,ratio,outputs,message", [
    ('extrapolation = "cubic"', "", "",
     r"experiment\.extrapolation: expected one of \['none', 'linear'\], found 'cubic'"),
    ('coupling = "iqn-ils"', "", "",
     r"experiment\.algorithm: iterative coupling runs the components Jacobi-style; expected "
     r"'jacobi', found 'gauss-seidel'"),
    ('adaptive = true', "", "", r"experiment\.algorithm: adaptive steps .* found 'gauss-seidel'"),
    ('parallel = true', "", "", r"experiment\.algorithm: parallel stepping"),
    ('algorithm = "jacobi"\nmin_step = 1e-6', "", "",
     r"experiment\.min_step: applies only with adaptive = true"),
    ('algorithm = "jacobi"\ntolerance = 1e-6', "", "",
     r"experiment\.tolerance: applies only with coupling other than 'explicit'"),
    ('algorithm = "jacobi"\ncoupling = "aitken"\nreuse = 1', "", "",
     r"experiment\.reuse: applies only with coupling = 'iqn-ils'"),
    ('algorithm = "jacobi"\nthreads = 2', "", "", r"experiment\.threads: applies only with "
                                                 r"parallel = true"),
    ('algorithm = "jacobi"\ncoupling = "iqn-ils"', "step_ratio = 2", "",
     r"components\.load\.step_ratio: iterative coupling step every component together; "
     r"expected 1, found 2"),
    ('algorithm = "jacobi"\nadaptive = true\nmin_step = 1e-3', "", "",
     r"experiment\.min_step: expected at most step = 0\.0001 s, found 0\.001"),
    ('algorithm = "jacobi"\nadaptive = true\nmin_step = 1.5e-10', "", "",
     r"experiment\.min_step: expected a whole number of nanoseconds"),
    ('algorithm = "jacobi"\nadaptive = true\nindicators = ["tdb.gap"]', "", "",
     r"experiment\.indicators\[0\]: unknown component 'tdb'"),
    ('algorithm = "jacobi"\nadaptive = true\nnominal = { "rotor.x" = -1.0 }', "", "",
     r'experiment\.nominal\."rotor\.x": expected a positive scale'),
    ('algorithm = "jacobi"\ncoupling = "iqn-ils"\niterations = 0', "", "",
     r"experiment\.iterations: expected an integer >= 1, found 0"),
    ('algorithm = "jacobi"\nadaptive = "yes"', "", "",
     r"experiment\.adaptive: expected true or false, found a string 'yes'"),
    ("", "", "chunk = 10", r"outputs\.chunk: applies only with stream = true"),
    ("", "", "stream = true\nchunk = 0", r"outputs\.chunk: expected an integer >= 1, found 0"),
])
def test_inconsistent_keys_are_errors_naming_the_key(experiment, ratio, outputs, message):
    with pytest.raises(ScenarioError, match=message) as info:
        parse(experiment=experiment, ratio=ratio, outputs=outputs)
    assert str(info.value).startswith("s.toml: ")


def test_a_bad_nominal_name_is_reported_before_anything_runs(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(text('algorithm = "jacobi"\ncoupling = "iqn-ils"\n'
                         'nominal = { "rotor.y" = 1e-4 }'))
    with pytest.raises(ScenarioError, match=re.escape('nominal."rotor.y": expected a connected '
                                                      "input or the source of a connection")):
        run_scenario(path, out_dir=tmp_path / "out", quiet=True)
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The same two coupled rotors run by each master; results and summaries."""
    out = {}
    base = tmp_path_factory.mktemp("runs")
    for name, experiment, outputs in (
            ("default", "", ""),
            ("jacobi", 'algorithm = "jacobi"', ""),
            ("linear", 'algorithm = "jacobi"\nextrapolation = "linear"\nparallel = true', ""),
            ("iterative", 'algorithm = "jacobi"\ncoupling = "iqn-ils"\ntolerance = 1e-10', ""),
            ("adaptive", 'algorithm = "jacobi"\nadaptive = true\nerror_tolerance = 1e-2\n'
                         'nominal = { "rotor.fx" = 10.0, "load.fx" = 10.0 }',
             "interval = 1e-3\nstream = true\nchunk = 3")):
        path = base / f"{name}.toml"
        path.write_text(text(experiment, outputs=outputs).replace(
            '[components.rotor]\nfmu = "builtin:jeffcott"',
            '[components.rotor]\nfmu = "builtin:jeffcott"\nparameters = { e = 1.5e-4 }'))
        r = run_scenario(path, out_dir=base / name, quiet=True)
        assert not r.partial, r.error
        out[name] = (r, json.loads(r.files["summary"].read_text()))
    return out


def test_summary_reports_the_statistics_of_each_master(runs):
    for name, (r, summary) in runs.items():
        st = summary["statistics"]
        print(f"{name}: {summary['algorithm']} {st['communication_steps']} steps, "
              f"{st['fmu_steps']} FMU steps, mean iterations {st['mean_iterations']:.2f}, "
              f"rejected {st['rejected_steps']}")
        assert summary["algorithm_options"]["step"] == 1e-4
    assert runs["default"][1]["statistics"]["communication_steps"] == 100
    assert runs["default"][1]["statistics"]["fmu_steps"] == 200
    assert runs["iterative"][1]["statistics"]["mean_iterations"] > 1
    assert runs["adaptive"][1]["statistics"]["communication_steps"] < 100
    assert runs["linear"][1]["algorithm_options"]["parallel"] is True


def test_the_masters_agree_on_the_coupled_rotors(runs):
    ref = runs["iterative"][0].results
    for name in ("jacobi", "linear", "adaptive"):
        r = runs[name][0]
        res = r.load() if r.streamed else r.results
        idx = np.searchsorted(ref.time, res.time - 1e-12)
        dev = np.max(np.abs(res["load.x"] - ref["load.x"][idx])) / np.max(np.abs(ref["load.x"]))
        print(f"{name} vs iterative: {dev:.2e}")
        assert dev < {"jacobi": 1e-2, "linear": 1e-3, "adaptive": 1e-3}[name]
