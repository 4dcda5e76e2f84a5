"""rotorcosim: FMU co-simulation of rotor/stator contact in rotating machines.

Subpackages
-----------
models        component equations (CasADi) and default data (paper Table 1)
fmus          component -> FMI 2.0 Co-Simulation FMU builder
cosim         the generic co-simulation engine: master, scenarios, results, SSP, sweeps
optimization  trapped-mode analysis, thermal-bend stability, actuation optimization
studies       the paper's studies, builtin scenarios and the ``rotorcosim`` command line
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("rotorcosim")
except PackageNotFoundError:  # pragma: no cover - running from an uninstalled tree
    __version__ = "0+unknown"
