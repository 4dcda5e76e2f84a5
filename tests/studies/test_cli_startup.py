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
