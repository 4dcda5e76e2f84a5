"""``rotorcosim run``: run a scenario (a builtin name, a TOML file or an SSP system)."""

from __future__ import annotations

import math
import signal
import sys
from pathlib import Path
from typing import Any, Mapping

from ..cosim import runfolder
from ..cosim.loading import builtin_scenarios, load_scenario
from ..cosim.figures import RENDERERS
from ..cosim.run import RunInterrupted, run_scenario
from ..cosim.runfolder import RunFolderError, interrupt_signals
from ..cosim.scenario import Scenario, ScenarioError, parse_scenario

__all__ = ["main_run", "default_out_dir"]

_SSP_SUFFIXES = (".ssp", ".ssd")


def _is_ssp(name: str) -> bool:
    return name.lower().endswith(_SSP_SUFFIXES) or (Path(name) / "SystemStructure.ssd").is_file()


def default_out_dir(name: str, scn: Scenario, *, reference: bool) -> Path:
    """The default run folder of a mode: ``runs/<scenario>``, ``runs/<scenario>-reference``
    or ``runs/<ssp file stem>-ssp`` (so that the modes never share a folder).

    Example
    -------
    >>> from rotorcosim.cosim.loading import load_scenario
    >>> str(default_out_dir("jeffcott", load_scenario("jeffcott"), reference=True))
    'runs/jeffcott-reference'
    """
    base = f"{Path(name).stem or Path(name).resolve().name}-ssp" if _is_ssp(name) else scn.name
    return Path("runs") / (f"{base}-reference" if reference else base)


def _check_step(step: float | None) -> None:
    if step is not None and not (math.isfinite(step) and step > 0.0):
        raise ScenarioError("--step", "", f"expected a positive communication step in "
                                          f"seconds, found {step!r}")


def _with_step(scn: Scenario, step: float) -> Scenario:
    """A TOML scenario with its ``[experiment] step`` replaced (checked as if written so)."""
    import tomllib

    import tomli_w

    data = tomllib.loads(scn.text)
    data.setdefault("experiment", {})["step"] = step
    return parse_scenario(tomli_w.dumps(data), origin=f"{scn.origin} (with --step {step!r})",
                          base_dir=scn.base_dir, name=scn.name)


def main_run(args) -> int:
    """``rotorcosim run [SCENARIO] [--out DIR] [--force] [--reference [--reference-method M]] [--step H] [--no-plots] [-q]``.

    ``SCENARIO`` defaults to the builtin ``fig9`` scenario (``jeffcott`` where
    that is not installed); ``--out`` defaults to :func:`default_out_dir`;
    ``--step`` replaces the communication step (for an SSP system without one,
    it gives it); ``--engine compiled|python`` overrides the scenario's
    ``[experiment] engine``; ``--no-plots`` writes no figure. Exit code 0:
    complete; 1: the run stopped early (partial results written); 2: invalid
    scenario, FMU or output folder (nothing written); 130 / 143: interrupted by
    SIGINT / SIGTERM.
    """
    name = getattr(args, "scenario", None)
    if name is None:
        name = "fig9" if "fig9" in builtin_scenarios() else "jeffcott"
    quiet = True if getattr(args, "quiet", False) else None
    reference = bool(getattr(args, "reference", False))
    step = getattr(args, "step", None)
    with interrupt_signals():
        try:
            _check_step(step)
            scn = load_scenario(name, step=step)
            if step is not None and not _is_ssp(name):
                scn = _with_step(scn, step)
            out = (Path(args.out) if getattr(args, "out", None)
                   else default_out_dir(name, scn, reference=reference))
            result = run_scenario(scn, out_dir=out, reference=reference, quiet=quiet,
                                  engine=getattr(args, "engine", None),
                                  reference_method=getattr(args, "reference_method", "cvodes"),
                                  force=bool(getattr(args, "force", False)),
                                  plots=not getattr(args, "no_plots", False),
                                  plot_renderer=getattr(args, "plot_renderer", RENDERERS[0]),
                                  figure_worker=getattr(args, "figure_worker", None))
        except (ScenarioError, RunFolderError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        except RunInterrupted as exc:
            return _interrupted(exc)
        except KeyboardInterrupt:
            return _interrupted(None)
        except OSError as exc:  # the disk filled up, a folder vanished, ...
            print(f"error: cannot write the run: {exc}", file=sys.stderr)
            return 2
    status = "partial" if result.partial else "complete"
    print(f"{scn.name}: {status}; results in {result.out_dir}")
    for kind, path in result.files.items():
        print(f"  {kind:<17} {path}")
    for key, value in _flat(result.figures):
        print(f"  {key:<40} {value}")
    for note in result.summary.get("notes", ()):
        print(f"note: {note}", file=sys.stderr)
    if result.partial:
        print(f"error: {result.error}", file=sys.stderr)
        return 1
    return 0


def _interrupted(exc: RunInterrupted | None) -> int:
    """Say what an interruption left behind; ``128 + signal`` (130 SIGINT, 143 SIGTERM)."""
    signum = runfolder.last_signal or signal.SIGINT
    what = signal.Signals(signum).name
    if exc is not None and exc.written:
        reached = exc.result.summary.get("reached_time") if exc.result is not None else None
        upto = f" (up to t = {reached:.6g} s)" if isinstance(reached, float) else ""
        print(f"interrupted ({what}): partial results{upto} written to {exc.out_dir}, "
              "marked partial in summary.json", file=sys.stderr)
    else:
        where = f"; {exc.out_dir} is unchanged" if exc is not None else ""
        print(f"interrupted ({what}) before the run wrote anything: nothing written{where}",
              file=sys.stderr)
    return 128 + int(signum)


def _flat(table: Mapping[str, Any], prefix: str = ""):
    """``(dotted key, scalar)`` pairs of a nested summary table, for printing."""
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            yield from _flat(value, name + ".")
        elif isinstance(value, float):
            yield name, f"{value:.6g}"
        elif isinstance(value, (int, bool, str)) or value is None:
            yield name, value
