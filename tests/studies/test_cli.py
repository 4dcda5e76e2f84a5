"""Command line: build, validate, info, help texts, errors."""

import subprocess
import sys

import pytest

from rotorcosim.studies.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "rotorcosim", *args], capture_output=True,
                          text=True, timeout=600)


@pytest.mark.parametrize("cmd", ["build", "validate", "info", "run", "sweep", "stability", "optimize",
                                 "export-ssp"])
def test_help(cmd):
    proc = run(cmd, "--help")
    assert proc.returncode == 0 and f"usage: rotorcosim {cmd}" in proc.stdout


def test_build_validate_info(tmp_path, capsys):
    assert main(["build", "jeffcott", "--out", str(tmp_path), "-q"]) == 0
    path = tmp_path / "jeffcott.fmu"
    assert str(path) in capsys.readouterr().out
    assert main(["validate", str(path)]) == 0
    assert "OK" in capsys.readouterr().out
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "fx" in out and "input" in out and "N/m" in out


def test_build_fmi3(tmp_path, capsys):
    from fmpy import read_model_description

    assert main(["build", "jeffcott", "--fmi", "3", "--out", str(tmp_path), "-q"]) == 0
    path = tmp_path / "jeffcott.fmu"
    assert str(path) in capsys.readouterr().out
    assert read_model_description(str(path)).fmiVersion == "3.0"
    assert main(["validate", str(path)]) == 0


def test_build_unknown_component(capsys):
    assert main(["build", "nosuch"]) == 2
    err = capsys.readouterr().err
    assert "unknown builtin component 'nosuch'" in err


def test_validate_reports_problems(tmp_path, capsys):
    bad = tmp_path / "bad.fmu"
    bad.write_text("not a zip")
    assert main(["validate", str(bad)]) == 1
    assert "not a zip archive" in capsys.readouterr().out


def test_export_ssp_then_run_it(tmp_path, capsys):
    ssp = tmp_path / "jeffcott.ssp"
    assert main(["export-ssp", "jeffcott", str(ssp)]) == 0
    assert ssp.is_file()
    assert main(["run", str(ssp), "--out", str(tmp_path / "run"), "-q"]) == 0
    assert (tmp_path / "run" / "summary.json").is_file()


def test_builtin_scenario_names_accept_hyphens():
    from rotorcosim.cosim.loading import load_scenario

    assert load_scenario("thermal-spiral").name == "thermal_spiral"


def test_run_with_no_plots_writes_the_results_only(tmp_path, capsys):
    assert main(["run", "jeffcott", "--out", str(tmp_path / "run"), "-q", "--no-plots"]) == 0
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == \
        ["results.csv", "results.h5", "summary.json"]


def test_run_forks_its_figure_process_before_the_engine_is_imported():
    code = ("import sys; from rotorcosim.studies.cli import _figure_worker; "
            "w = _figure_worker('run', ['run', 'fig9']); "
            "print(w.forked, 'rotorcosim.cosim.run' in sys.modules, 'numpy' in sys.modules); "
            "w.abort(); "
            "print(_figure_worker('run', ['run', '--no-plots']), _figure_worker('sweep', []))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[:2] == ["True False False", "None None"]


def test_run_of_a_scenario_without_plots_draws_nothing(tmp_path):
    # jeffcott has a [plots] table; the same system without it draws nothing
    from rotorcosim.cosim.loading import load_scenario

    text = load_scenario("jeffcott").text
    head, _sep, tail = text.partition("[plots]")
    assert _sep, "jeffcott.toml: expected a [plots] table"
    rest = tail.split("\n[", 1)
    path = tmp_path / "bare.toml"
    path.write_text(head + ("[" + rest[1] if len(rest) > 1 else ""))
    out = run("run", str(path), "--out", str(tmp_path / "run"), "-q")
    assert out.returncode == 0, out.stderr
    assert not list((tmp_path / "run").glob("*.png"))


def test_run_draws_with_pillow_unless_matplotlib_is_asked_for(tmp_path):
    from PIL import Image

    for renderer, mode in (("pillow", "RGB"), ("matplotlib", "RGBA")):
        out = tmp_path / renderer
        args = ["run", "jeffcott", "--out", str(out), "-q"]
        if renderer == "matplotlib":
            args += ["--plot-renderer", "matplotlib"]
        assert main(args) == 0
        with Image.open(out / "orbit.png") as img:  # matplotlib's PNGs keep an alpha channel
            assert img.mode == mode and img.size == (600, 600)  # one panel: no angle
    bad = run("run", "jeffcott", "--out", str(tmp_path / "bad"), "--plot-renderer", "svg")
    assert bad.returncode == 2 and "--plot-renderer" in bad.stderr and "'svg'" in bad.stderr
    assert not (tmp_path / "bad").exists()


def test_the_figure_process_imports_only_what_the_renderer_needs():
    code = ("from rotorcosim.studies.cli import _plot_renderer as r; "
            "print(r(['run']), r(['run', '--plot-renderer', 'matplotlib']), "
            "r(['run', '--plot-renderer=matplotlib', 'fig9']))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["pillow", "matplotlib", "matplotlib"]


def test_run_scenario_refuses_an_unknown_renderer(tmp_path):
    from rotorcosim.cosim.run import run_scenario

    with pytest.raises(ValueError, match="plot_renderer: expected one of pillow, matplotlib, "
                                         "found 'png'"):
        run_scenario("jeffcott", out_dir=tmp_path / "run", plot_renderer="png")
    assert not (tmp_path / "run").exists()
