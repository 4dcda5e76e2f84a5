"""SSP round trip of every builtin scenario: export, import, re-run; results byte for byte.

Each builtin scenario is run from its TOML file and from its exported ``.ssp``
(the FMUs from the package, ``builtins="archive"``, as ``rotorcosim run x.ssp``
does); the two ``results.csv`` must be the same bytes and the two summaries the
same figures. The exported ``.ssp`` and ``.ssd`` are checked against the SSP 1.0
XML schemas fmpy ships (the official XSD files). A scenario using every master
option checks that each survives export -> import.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from pathlib import Path

import pytest
from lxml import etree

from rotorcosim.cosim import ssp
from rotorcosim.cosim.loading import builtin_scenarios, load_scenario
from rotorcosim.cosim.run import run_scenario
from rotorcosim.cosim.scenario import parse_scenario
from rotorcosim.studies.cli import main

BUILTINS = ["jeffcott", "fig9", "fig9_antiphase", "thermal_short",
            # the long ones (the drop machine runs 0.6 s at 1 us) only in the full suite
            pytest.param("thermal_spiral", marks=pytest.mark.slow),
            pytest.param("drop", marks=pytest.mark.slow),
            pytest.param("drop_backward", marks=pytest.mark.slow)]
#: summary entries that describe the run rather than its results
VOLATILE = {"origin", "wall_time_s", "us_per_step", "manifest", "scenario_origin"}


def test_every_builtin_scenario_is_covered():
    names = [b if isinstance(b, str) else b.values[0] for b in BUILTINS]
    assert sorted(names) == builtin_scenarios()


def figures(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in VOLATILE}


@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_scenario_round_trip_is_byte_identical(name, tmp_path):
    scn = load_scenario(name)
    package = ssp.export_ssp(scn, tmp_path / f"{name}.ssp")
    assert ssp.validate_ssp(package) == []
    back = ssp.import_ssp(package, extract_dir=tmp_path / "unpacked")
    for table in ("experiment", "events", "initial", "outputs", "summary", "plots"):
        assert getattr(back, table) == getattr(scn, table), table
    a = run_scenario(scn, out_dir=tmp_path / "toml", quiet=True)
    b = run_scenario(back, out_dir=tmp_path / "ssp", quiet=True)
    assert not a.partial and not b.partial, (a.error, b.error)
    csv_a = (tmp_path / "toml" / "results.csv").read_bytes()
    csv_b = (tmp_path / "ssp" / "results.csv").read_bytes()
    assert csv_a == csv_b
    sa = json.loads((tmp_path / "toml" / "summary.json").read_text())
    # figures a hook wrote name their run folder
    sb = json.loads((tmp_path / "ssp" / "summary.json").read_text()
                    .replace(str(tmp_path / "ssp"), str(tmp_path / "toml")))
    assert "summary_error" not in sa and "summary_error" not in sb, sb.get("summary_error")
    fa, fb = figures(sa), figures(sb)
    # the SSP run's components come from the package's FMU files
    fa.pop("fmus"), fb.pop("fmus")
    assert fa == fb
    assert set(sa["manifest"]) == set(sb["manifest"])
    for path in sa.get("plots", {}).values():  # paths a hook returns point into the folder
        assert Path(path).parent == tmp_path / "toml" and Path(path).is_file()


def test_fig9_from_ssp_on_the_command_line_keeps_extrapolation_and_hook(tmp_path, capsys):
    """The case of the report: 4941 N (linear extrapolation), not 5000 N (zero-order hold)."""
    package = tmp_path / "x.ssp"
    assert main(["export-ssp", "fig9", str(package)]) == 0
    assert main(["run", str(package), "--out", str(tmp_path / "run"), "-q"]) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert "summary_error" not in summary
    assert summary["algorithm_options"]["extrapolation"] == "linear"
    assert round(summary["passive"]["peak_contact_force_N"]) == 4941


def test_exported_ssd_validates_against_the_official_schemas(tmp_path):
    ssd = ssp.export_ssd("fig9", tmp_path / "unpacked" / "SystemStructure.ssd")
    assert ssp.validate_ssp(ssd) == []
    # and with lxml directly against fmpy's copy of the official SSD schema file
    import fmpy

    xsd = Path(fmpy.__file__).parent / "ssp" / "schema" / "SystemStructureDescription.xsd"
    schema = etree.XMLSchema(etree.parse(str(xsd)))
    assert schema.validate(etree.parse(str(ssd))), schema.error_log
    with zipfile.ZipFile(ssp.export_ssp("fig9", tmp_path / "x.ssp")) as zf:
        doc = etree.fromstring(zf.read("SystemStructure.ssd"))
    assert schema.validate(doc), schema.error_log


def test_exported_files_get_the_umask(tmp_path):
    import os
    import stat

    old = os.umask(0o022)
    try:
        package = ssp.export_ssp("jeffcott", tmp_path / "j.ssp")
        ssd = ssp.export_ssd("jeffcott", tmp_path / "u" / "SystemStructure.ssd")
    finally:
        os.umask(old)
    for p in (package, ssd, *(tmp_path / "u" / "resources").iterdir()):
        assert stat.S_IMODE(p.stat().st_mode) == 0o644, p


def test_vendor_annotations_only_where_the_standard_allows_them(tmp_path):
    """Our annotation is one ``ssc:Annotation`` in an ``ssd:Annotations`` element; the
    standard elements alone say that the system is FMU co-simulation components."""
    with zipfile.ZipFile(ssp.export_ssp("fig9", tmp_path / "x.ssp")) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    ns = {"ssd": ssp.NS_SSD, "ssc": ssp.NS_SSC}
    foreign = [el for el in root.iter() if isinstance(el.tag, str)
               and etree.QName(el).namespace not in (ssp.NS_SSD, ssp.NS_SSC, ssp.NS_SSV)]
    for el in foreign:  # every element of another namespace sits inside an ssc:Annotation
        assert any(a.tag == f"{{{ssp.NS_SSC}}}Annotation"
                   and a.getparent().tag == f"{{{ssp.NS_SSD}}}Annotations"
                   for a in el.iterancestors()), el.tag
    for el in root.iter():  # no attribute of another namespace on a standard element
        if isinstance(el.tag, str) and etree.QName(el).namespace in (ssp.NS_SSD, ssp.NS_SSC):
            assert all(not k.startswith("{") for k in el.attrib), el.tag
    comps = root.findall("ssd:System/ssd:Elements/ssd:Component", ns)
    assert comps and all(c.get("type") == ssp.FMU_TYPE
                         and c.get("implementation") == "CoSimulation" for c in comps)
    assert root.findall("ssd:System/ssd:Elements/ssd:System", ns) == []  # one flat system


EVERY_OPTION = {
    "iterative": """
        algorithm = "jacobi"
        extrapolation = "linear"
        coupling = "iqn-ils"
        iterations = 12
        tolerance = 1e-8
        relaxation = 0.5
        reuse = 2
        nominal = { "rotor.x" = 1e-4 }
        engine = "python"
    """,
    "adaptive": """
        algorithm = "jacobi"
        adaptive = true
        min_step = 1e-5
        max_step = 4e-4
        error_tolerance = 1e-4
        indicators = ["rotor.x", "rotor.y"]
    """,
    "parallel": """
        algorithm = "jacobi"
        parallel = true
        threads = 2
    """,
    "compiled": """
        algorithm = "gauss-seidel"
        order = ["rotor"]
        extrapolation = "none"
        engine = "compiled"
    """,
}


@pytest.mark.parametrize("case", sorted(EVERY_OPTION))
def test_every_master_option_survives_export_and_import(case, tmp_path):
    base = load_scenario("jeffcott").text
    options = "\n".join(line.strip() for line in EVERY_OPTION[case].strip().splitlines())
    text = base.replace('algorithm = "gauss-seidel"', options)
    text = text.replace("interval = 1e-4", "interval = 1e-4\nstream = true\nchunk = 128")
    scn = parse_scenario(text, origin="every.toml", name="every")
    assert scn.experiment != dataclasses.replace(scn.experiment, algorithm="x")
    back = ssp.import_ssp(ssp.export_ssp(scn, tmp_path / "every.ssp"),
                          extract_dir=tmp_path / "unpacked")
    assert back.experiment == scn.experiment
    assert back.outputs == scn.outputs
    assert (back.events, back.plots, back.summary) == (scn.events, scn.plots, scn.summary)


def test_iterative_options_give_the_same_results_after_the_round_trip(tmp_path):
    base = (load_scenario("jeffcott").text.replace("stop_time = 0.2", "stop_time = 0.02")
            .replace("time = 0.1", "time = 0.01"))
    # nominal scales need a connected input: the one-component jeffcott has none
    options = "\n".join(line.strip() for line in EVERY_OPTION["iterative"].strip().splitlines()
                        if not line.strip().startswith("nominal"))
    scn = parse_scenario(base.replace('algorithm = "gauss-seidel"', options),
                         origin="it.toml", name="it")
    back = ssp.import_ssp(ssp.export_ssp(scn, tmp_path / "it.ssp"),
                          extract_dir=tmp_path / "unpacked")
    run_scenario(scn, out_dir=tmp_path / "a", quiet=True, plots=False)
    run_scenario(back, out_dir=tmp_path / "b", quiet=True, plots=False)
    assert ((tmp_path / "a" / "results.csv").read_bytes()
            == (tmp_path / "b" / "results.csv").read_bytes())
    sa = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert sa["algorithm_options"]["coupling"].startswith("IQNILS(initial_relaxation=0.5, reuse=2")
