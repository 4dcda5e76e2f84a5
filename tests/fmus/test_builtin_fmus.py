"""Every builtin component builds into an FMU that passes fmpy's and this package's validation."""

import pytest
from fmpy.validation import validate_fmu

from rotorcosim.studies.cli import main
from rotorcosim.fmus import build_fmu
from rotorcosim.models.registry import builtin_component, builtin_names


@pytest.mark.slow
@pytest.mark.parametrize("name", builtin_names())
def test_builtin_fmu_validates(name, capsys):
    path = build_fmu(builtin_component(name))
    assert validate_fmu(str(path)) == []
    assert main(["validate", str(path)]) == 0
    assert f"{path}: OK" in capsys.readouterr().out
