"""``rotorcosim run``: run a scenario (a builtin name, a TOML file or an SSP system)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Mapping

from ..cosim.loading import builtin_scenarios, load_scenario
from ..cosim.run import run_scenario
from ..cosim.scenario import ScenarioError

__all__ = ["main_run"]


def main_run(args) -> int:
    """``rotorcosim run [SCENARIO] [--out DIR] [--reference [--reference-method M]] [--engine E] [-q]``.

    ``SCENARIO`` defaults to the builtin ``fig9`` scenario (``jeffcott`` where
    that is not installed); ``--out`` defaults to ``runs/<scenario name>``;
    ``--engine compiled|python`` overrides the scenario's ``[experiment] engine``.
    Exit code 0: complete; 1: the run stopped early (partial results
    written); 2: invalid scenario or FMU (nothing written); 130: interrupted.
    """
    name = getattr(args, "scenario", None)
    if name is None:
        name = "fig9" if "fig9" in builtin_scenarios() else "jeffcott"
    quiet = True if getattr(args, "quiet", False) else None
    try:
        scn = load_scenario(name, step=getattr(args, "step", None))
        out = Path(args.out) if getattr(args, "out", None) else Path("runs") / scn.name
        result = run_scenario(scn, out_dir=out, reference=bool(getattr(args, "reference", False)),
                              quiet=quiet, engine=getattr(args, "engine", None),
                              reference_method=getattr(args, "reference_method", "cvodes"))
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: partial results written", file=sys.stderr)
        return 130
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
