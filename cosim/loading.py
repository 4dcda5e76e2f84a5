"""Loading a scenario by builtin name, from a TOML file, or from an SSP system.

:func:`load_scenario` is the one entry point for "what to run": it finds builtin
scenarios in the ``scenarios/`` folders that installed packages register under the
``rotorcosim.scenarios`` entry-point group, parses TOML files with
:func:`~rotorcosim.cosim.scenario.parse_scenario` and imports SSP systems with
:func:`~rotorcosim.cosim.ssp.import_ssp`.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from .scenario import _BUILTIN_NAME, Scenario, ScenarioError, parse_scenario

__all__ = ["load_scenario", "builtin_scenarios"]


def _scenario_folders() -> list:
    """The ``scenarios/`` folders of the packages registered as scenario sources.

    A package registers itself under the ``rotorcosim.scenarios`` entry-point group
    (the value names the package whose ``scenarios/`` folder holds the files); the
    master itself knows no scenario.
    """
    from importlib.metadata import entry_points

    folders = []
    for ep in sorted(entry_points(group="rotorcosim.scenarios"), key=lambda e: e.name):
        try:
            folder = resources.files(ep.value) / "scenarios"
        except ModuleNotFoundError:  # pragma: no cover - a stale registration
            continue
        if folder.is_dir():
            folders.append(folder)
    return folders


def builtin_scenarios() -> list[str]:
    """Names of the builtin scenarios (the ``scenarios/`` folders of registered packages)."""
    return sorted({p.name[:-5] for folder in _scenario_folders() for p in folder.iterdir()
                   if p.name.endswith(".toml")})


def load_scenario(scenario: str | os.PathLike, *, step: float | None = None) -> Scenario:
    """Load a scenario from a TOML file or by builtin name (``"jeffcott"``).

    A string that names an existing file, or ends in ``.toml``, is a path;
    otherwise it names a builtin scenario (see :func:`builtin_scenarios`). An
    SSP system (``.ssp``, ``.ssd`` or a folder with ``SystemStructure.ssd``) is
    imported with :func:`rotorcosim.cosim.ssp.import_ssp`; ``step`` gives its
    communication step when it does not carry one.

    Example
    -------
    >>> from rotorcosim.cosim.loading import load_scenario
    >>> load_scenario("jeffcott").components["rotor"].fmu
    'builtin:jeffcott'
    """
    s = os.fspath(scenario)
    path = Path(s)
    if s.lower().endswith((".ssp", ".ssd")) or (path / "SystemStructure.ssd").is_file():
        from .ssp.importer import (
            import_ssp,  # an SSP system: its annotation carries the rest
        )

        return import_ssp(s, step=step)
    if not path.is_file() and not s.endswith(".toml") and _BUILTIN_NAME.match(s):
        # builtin files use identifiers; "thermal-spiral" finds thermal_spiral.toml
        found = [f / f"{s.replace('-', '_')}.toml" for f in _scenario_folders()]
        found = [r for r in found if r.is_file()]
        res = found[0] if found else None
        if res is None:
            raise ScenarioError(s, "", f"unknown scenario: not a file and not a builtin "
                                       f"scenario; expected a .toml path or one of "
                                       f"{builtin_scenarios()}")
        with resources.as_file(res) as p:
            return parse_scenario(p.read_text(), origin=res.name, base_dir=p.parent,
                                  name=res.name[:-5])
    if not path.is_file():
        raise ScenarioError(str(path), "", "scenario file not found")
    return parse_scenario(path.read_text(), origin=str(path), base_dir=path.parent.resolve())
