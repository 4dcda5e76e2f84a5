"""check_fmu / validate: run-time severity of each problem, and which check found it."""

import re
import shutil
import zipfile

from rotorcosim.fmus import build_fmu
from rotorcosim.fmus.validate import check_fmu, validate
from rotorcosim.models.registry import builtin_component


def _rewrite_md(src, dst, edit):
    """Copy an FMU with its modelDescription.xml passed through ``edit``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            zout.writestr(item, data)
    return dst


def test_builtin_fmus_of_both_versions_have_no_problem():
    c = builtin_component("tdb")
    for version in (2, 3):
        path = build_fmu(c, fmi_version=version)
        assert check_fmu(path) == [] and validate(path) == []


def test_fmpy_structure_problem_is_a_warning_not_an_error(tmp_path):
    """InitialUnknowns that fmpy does not expect: run goes on, so validate accepts the FMU."""
    src = build_fmu(builtin_component("jeffcott"))
    bad = _rewrite_md(src, tmp_path / "jeffcott.fmu",
                      lambda t: re.sub(r"<InitialUnknowns>.*?</InitialUnknowns>",
                                       "<InitialUnknowns/>", t, flags=re.S))
    problems = check_fmu(bad)
    assert problems and all(p.severity == "warning" for p in problems)
    assert any(p.check == "fmpy.validation" and not p.own and "InitialUnknowns" in p.message
               for p in problems)
    assert validate(bad) == []
    assert str(problems[0]).startswith("warning: ") and "[fmpy.validation]" in str(problems[0])


def test_errors_are_what_run_cannot_get_past(tmp_path):
    src = build_fmu(builtin_component("jeffcott"))
    no_binary = tmp_path / "nobin.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(no_binary, "w") as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):
                zout.writestr(item, zin.read(item.filename))
    (p,) = [p for p in check_fmu(no_binary) if p.severity == "error"]
    assert "no binary binaries/linux64/jeffcott.so" in p.message and p.own
    wrong_guid = _rewrite_md(src, tmp_path / "guid.fmu",
                             lambda t: re.sub(r'guid="[^"]*"', 'guid="{0}"', t))
    errs = validate(wrong_guid)
    assert len(errs) == 1 and "instantiate/initialize/step failed" in errs[0]
    bad = tmp_path / "bad.fmu"
    bad.write_text("not a zip")
    assert validate(bad) == [f"{bad}: not a zip archive (an FMU is a zip file)"]
    fmi1 = _rewrite_md(src, tmp_path / "v1.fmu", lambda t: t.replace('fmiVersion="2.0"',
                                                                       'fmiVersion="2.5"'))
    (err,) = validate(fmi1)
    assert "Unsupported FMI version: 2.5" in err


def test_undeclared_unit_is_a_warning(tmp_path):
    src = build_fmu(builtin_component("jeffcott"))
    bad = _rewrite_md(src, tmp_path / "jeffcott.fmu",
                      lambda t: re.sub(r'<Unit name="N/m">.*?</Unit>', "", t, flags=re.S))
    msgs = [(p.severity, p.check) for p in check_fmu(bad) if "N/m" in p.message]
    assert ("warning", "rotorcosim: units") in msgs
    assert validate(bad) == []
    shutil.rmtree(tmp_path, ignore_errors=True)
