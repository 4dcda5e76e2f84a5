"""``rotorcosim run`` does not import the modules of the other commands; the help lists all."""

import subprocess
import sys

from rotorcosim.studies import cli

OTHERS = ("rotorcosim.cosim.sweep", "rotorcosim.studies.stability", "rotorcosim.optimization.cli")


def _imported_after(code: str) -> list[str]:
    out = subprocess.run([sys.executable, "-c", f"import sys\n{code}\n"
                          f"print([m for m in {OTHERS!r} if m in sys.modules])"],
                         capture_output=True, text=True, check=True)
    return eval(out.stdout.strip().splitlines()[-1])


def test_the_run_parser_leaves_the_other_commands_modules_unimported():
    assert _imported_after("from rotorcosim.studies.cli import build_parser\n"
                           "build_parser('run').parse_args(['run', 'fig9', '-q'])") == []
    assert _imported_after("from rotorcosim.studies.cli import build_parser\n"
                           "build_parser(None)") == list(OTHERS)


def test_every_command_is_still_there_without_one_named():
    sub = next(a for a in cli.build_parser()._actions if a.dest == "command")
    assert {"run", "build", "sweep", "stability", "optimize"} <= set(sub.choices)
    run_only = next(a for a in cli.build_parser("run")._actions if a.dest == "command")
    assert set(run_only.choices) == set(cli.CORE_COMMANDS)


def _entry(args, tmp_path):
    code = (f"import sys\nsys.argv = ['rotorcosim'] + {args!r}\n"
            "from rotorcosim.studies.cli import entry\nentry()\n")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path)


def test_the_console_script_leaves_run_at_once_with_its_output_and_status(tmp_path):
    """``run`` ends with os._exit: its status, its buffered output and its files are all there."""
    out = tmp_path / "out"
    done = _entry(["run", "jeffcott", "--out", str(out)], tmp_path)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == f"jeffcott: complete; results in {out}"
    assert lines[-1].split() == ["summary", str(out / "summary.json")]  # printed last
    assert sorted(p.name for p in out.iterdir()) == ["orbit.png", "results.csv", "results.h5",
                                                       "summary.json"]
    bad = _entry(["run", "no_such_scenario", "--out", str(tmp_path / "x")], tmp_path)
    assert bad.returncode == 2 and "no_such_scenario" in bad.stderr
    info = _entry(["info", "no_such.fmu"], tmp_path)       # other commands exit as usual
    assert info.returncode == 2 and "no_such.fmu" in info.stderr
