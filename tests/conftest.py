"""Shared fixtures. FMUs are built into a fresh cache per test run so every run builds for real."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

# one BLAS thread: small dense eigenproblems get slower, not faster, with two
# threads on a loaded two-core machine
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")



def _session_cache() -> Path:
    """A fresh FMU cache for this test run, shared by its pytest-xdist workers.

    The workers of one run see the same ``PYTEST_XDIST_TESTRUNUID``, so they
    reuse each other's builds (cache writes are atomic: temporary file, then
    rename); a run without xdist gets a folder of its own.
    """
    run_id = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    if not run_id:
        return Path(tempfile.mkdtemp(prefix="rotorcosim-test-cache-"))
    path = Path(tempfile.gettempdir()) / f"rotorcosim-test-cache-{run_id}"
    path.mkdir(exist_ok=True)
    return path


_CACHE = _session_cache()
os.environ["ROTORCOSIM_CACHE"] = str(_CACHE)
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def fmu_cache() -> Path:
    return _CACHE


@pytest.fixture(scope="session")
def jeffcott_component():
    from rotorcosim.models.jeffcott import jeffcott

    return jeffcott()


@pytest.fixture(scope="session")
def jeffcott_fmu(jeffcott_component):
    from rotorcosim.fmus import build_fmu

    return build_fmu(jeffcott_component, n_substeps=20)


def _assert_same_bits(compiled, python):
    """Two results of one run, ``engine="compiled"`` and ``engine="python"``, agree to the bit.

    Same columns, same times, every column ``np.array_equal``, same master
    statistics; both complete.
    """
    import numpy as np

    assert compiled.metadata["engine"] == "compiled" and python.metadata["engine"] == "python"
    assert not compiled.partial and not python.partial
    assert compiled.names == python.names and np.array_equal(compiled.time, python.time)
    for j, name in enumerate(compiled.names):
        assert np.array_equal(compiled.values[:, j], python.values[:, j]), name
    assert compiled.metadata["statistics"] == python.metadata["statistics"]


@pytest.fixture(scope="session")
def assert_same_bits():
    """``assert_same_bits(compiled, python)``: the engines' results agree to the bit."""
    return _assert_same_bits


@pytest.fixture
def run_notebook(monkeypatch):
    """Execute ``notebooks/NAME`` with its small settings (``ROTORCOSIM_NOTEBOOK_FAST=1``).

    Returns ``(text, figures)``: the stream output of every code cell joined, and the
    number of PNG images shown.
    """
    import nbformat
    from nbclient import NotebookClient

    def run(name: str) -> tuple[str, int]:
        monkeypatch.setenv("ROTORCOSIM_NOTEBOOK_FAST", "1")
        monkeypatch.setenv("OPENBLAS_NUM_THREADS", "1")
        path = Path(__file__).resolve().parents[1] / "notebooks" / name
        nb = nbformat.read(path, as_version=4)
        NotebookClient(nb, timeout=300, kernel_name="python3",
                       resources={"metadata": {"path": str(path.parent)}}).execute()
        outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
        text = "\n".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
        return text, sum(1 for o in outputs if "image/png" in o.get("data", {}))

    return run
