"""Packaging: namespaced import names, no bare top-level packages in the wheel."""

import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAPPED = {"rotorcosim": "package", "rotorcosim.models": "models", "rotorcosim.fmus": "fmus",
          "rotorcosim.cosim": "cosim", "rotorcosim.optimization": "optimization",
          "rotorcosim.studies": "studies"}


def test_every_package_folder_is_declared():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    declared = set(cfg["packages"])
    assert cfg["package-dir"] == MAPPED
    found = set()
    for name, folder in MAPPED.items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder).parts
            found.add(".".join((name, *rel)))
    assert found == declared, f"undeclared: {found - declared}, missing: {declared - found}"


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                           str(out), str(ROOT)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    (whl,) = out.glob("rotorcosim-*.whl")
    return whl


@pytest.mark.slow
def test_wheel_has_only_the_rotorcosim_namespace(wheel):
    with zipfile.ZipFile(wheel) as z:
        tops = {n.split("/")[0] for n in z.namelist()}
        names = set(z.namelist())
    assert {t for t in tops if not t.endswith(".dist-info")} == {"rotorcosim"}
    assert "rotorcosim/fmus/c/fmi2_wrapper.c" in names
    assert "rotorcosim/models/data/table1.toml" in names
    assert "rotorcosim/cosim/engine/c/fastloop.c" in names
    assert "rotorcosim/cosim/c/csvtext.c" in names
    assert "rotorcosim/studies/scenarios/fig9.toml" in names


def test_installed_wheel_imports_namespaced_names_only(wheel, tmp_path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                    str(target), str(wheel)], check=True, timeout=600)
    code = (
        "import sys; sys.path.insert(0, sys.argv[1]); "
        "sys.path = [p for p in sys.path if 'site-packages' in p or p == sys.argv[1] "
        "or 'lib/python' in p]; "
        "import rotorcosim.cosim, rotorcosim.models, rotorcosim.fmus, rotorcosim.optimization; "
        "import rotorcosim.studies; "
        "assert rotorcosim.models.__file__.startswith(sys.argv[1]), rotorcosim.models.__file__\n"
        "from rotorcosim.cosim.loading import builtin_scenarios\n"
        "assert 'fig9' in builtin_scenarios(), builtin_scenarios()\n"
        "try:\n    import models\nexcept ImportError:\n    print('no bare models')\n"
    )
    # run outside the repository so its folders are not on sys.path
    proc = subprocess.run([sys.executable, "-c", code, str(target)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "no bare models" in proc.stdout
