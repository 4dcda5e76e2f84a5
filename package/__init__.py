"""rotorcosim: FMU co-simulation of rotor/stator contact in rotating machines.

Subpackages
-----------
models        component equations (CasADi) and default data (paper Table 1)
fmus          component -> FMI 2.0 Co-Simulation FMU builder
cosim         the generic co-simulation engine: master, scenarios, results, SSP, sweeps
optimization  trapped-mode analysis, thermal-bend stability, actuation optimization
studies       the paper's studies, builtin scenarios and the ``rotorcosim`` command line
"""


def __getattr__(name: str):
    """``__version__``, looked up when first asked for (importlib.metadata costs 50-80 ms)."""
    if name != "__version__":
        raise AttributeError(f"module 'rotorcosim' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        value = version("rotorcosim")
    except PackageNotFoundError:  # pragma: no cover - running from an uninstalled tree
        value = "0+unknown"
    globals()["__version__"] = value
    return value
