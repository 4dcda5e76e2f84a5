"""SSP 1.0 import/export: schema validity, lossless round trips, third-party files, errors.

The system under test: two Jeffcott rotors (``builtin:jeffcott``) coupled by a
spring FMU built here, whose b-side displacement inputs are in millimetres
(so a unit-converting connection appears), with a multi-rate component,
events, initial values, a connection offset and every optional scenario
table. Runs are short (200 communication steps).
"""

from __future__ import annotations

import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

fmus = pytest.importorskip("rotorcosim.fmus")

from rotorcosim.cosim import ssp  # noqa: E402
from rotorcosim.cosim.run import execute_scenario  # noqa: E402
from rotorcosim.cosim.scenario import parse_scenario  # noqa: E402
from rotorcosim.cosim.loading import load_scenario
from rotorcosim.cosim.slaves import file_sha256  # noqa: E402
from rotorcosim.models.component import ComponentBuilder  # noqa: E402

NS = {"ssd": ssp.NS_SSD, "ssc": ssp.NS_SSC, "ssv": ssp.NS_SSV, "rc": ssp.NS_SCENARIO}


def spring():
    """Linear spring between two rotors; the b-side displacements are in mm."""
    b = ComponentBuilder("ssp_spring", description="coupling spring, b side in mm")
    k = b.parameter("k_s", 1.5e5, unit="N/m", description="spring stiffness",
                    bounds=(0.0, 1e12), tunable=True)
    xa = b.input("xa", unit="m", description="rotor a displacement, x")
    ya = b.input("ya", unit="m", description="rotor a displacement, y")
    xb = b.input("xb", unit="mm", description="rotor b displacement, x")
    yb = b.input("yb", unit="mm", description="rotor b displacement, y")
    b.output("fxa", -k * (xa - 1e-3 * xb), unit="N", description="force on a, x")
    b.output("fya", -k * (ya - 1e-3 * yb), unit="N", description="force on a, y")
    b.output("fxb", k * (xa - 1e-3 * xb), unit="N", description="force on b, x")
    b.output("fyb", k * (ya - 1e-3 * yb), unit="N", description="force on b, y")
    return b.build()


@pytest.fixture(scope="module")
def spring_fmu(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("spring")
    dest = folder / "spring.fmu"
    shutil.copyfile(fmus.build_fmu(spring()), dest)
    return dest


SCENARIO = """
name = "coupled"
description = "two Jeffcott rotors coupled by a spring"

[experiment]
stop_time = 0.002
step = 1e-5
algorithm = "{algorithm}"
{order}

[components.ra]
fmu = "builtin:jeffcott"
build = {{ n_substeps = 10 }}
parameters = {{ k = 3.0e5, e = 1e-4, speed = 900.0 }}

[components.rb]
fmu = "builtin:jeffcott"
build = {{ n_substeps = 10 }}
step_ratio = 2
parameters = {{ c = 250.0 }}

[components.s]
fmu = "spring.fmu"
parameters = {{ k_s = 2e5 }}

[[connections]]
from = "ra.x"
to = "s.xa"

[[connections]]
from = "ra.y"
to = "s.ya"
offset = 1e-6

[[connections]]
from = "rb.x"
to = "s.xb"
factor = 1000.0

[[connections]]
from = "rb.y"
to = "s.yb"
factor = 1000.0

[[connections]]
from = "s.fxa"
to = "ra.fx"

[[connections]]
from = "s.fya"
to = "ra.fy"

[[connections]]
from = "s.fxb"
to = "rb.fx"

[[connections]]
from = "s.fyb"
to = "rb.fy"
factor = 1.0

[[events]]
time = 0.001
set = {{ "ra.speed" = 1100.0, "s.k_s" = 1e5 }}

[[events]]
time = 0.0015
set = {{ "ra.beta" = 0.5 }}

[initial]
"rb.x_pos" = 1e-5
"ra.y_vel" = -2e-3

[outputs]
variables = ["ra.x", "ra.y", "rb.x", "rb.y", "s.fxa", "s.fyb"]
interval = 2e-5

[summary]
function = "rotorcosim.cosim.contact_metrics:contact_fraction"
options = {{ span = [0.0, 0.002], label = "rub", nested = {{ on = true, n = 3 }} }}

[plots]
orbit = ["ra.x", "ra.y"]
clearance = 2e-4
force = "s.fxa"
"""


def make_scenario(spring_fmu: Path, algorithm: str = "gauss-seidel"):
    order = 'order = ["ra", "s", "rb"]' if algorithm == "gauss-seidel" else ""
    text = SCENARIO.format(algorithm=algorithm, order=order)
    return parse_scenario(text, origin="coupled.toml", base_dir=spring_fmu.parent)


@pytest.fixture(scope="module")
def scenario(spring_fmu):
    return make_scenario(spring_fmu)


@pytest.fixture(scope="module")
def exported(scenario, tmp_path_factory) -> Path:
    return ssp.export_ssp(scenario, tmp_path_factory.mktemp("export") / "coupled.ssp")


@pytest.fixture(scope="module")
def reference_results(scenario):
    res = execute_scenario(scenario, quiet=True)
    assert not res.partial, res.error
    return res


def structure(s, *, fmu: bool = True) -> dict:
    """Everything a scenario says, without its file name/text (and optionally FMU refs)."""
    return {
        "name": s.name, "description": s.description, "experiment": s.experiment,
        "components": {n: ((c.fmu, dict(c.build)) if fmu else (), dict(c.parameters),
                           c.step_ratio) for n, c in s.components.items()},
        "connections": [(c.source, c.target, c.factor, c.offset) for c in s.connections],
        "events": [(e.time, dict(e.values)) for e in s.events],
        "initial": dict(s.initial), "outputs": s.outputs, "summary": s.summary,
        "plots": s.plots,
    }


def ssd_root(ssp_path: Path):
    with zipfile.ZipFile(ssp_path) as zf:
        return etree.fromstring(zf.read("SystemStructure.ssd"))


# ---------------------------------------------------------------------------
# export


def test_export_validates_against_ssp_schema_and_fmpy_reads_it(exported, scenario, tmp_path):
    from fmpy.ssp.ssd import read_ssd, validate_tree

    assert ssp.validate_ssp(exported) == []
    # fmpy's own reader validates against SystemStructureDescription.xsd independently
    ssd = read_ssd(str(exported), validate=True)
    assert [e.name for e in ssd.system.elements] == ["ra", "rb", "s"]
    assert len(ssd.system.connections) == len(scenario.connections)
    for resources in ("copy", "reference"):
        path = ssp.export_ssd(scenario, tmp_path / resources / "system.ssd",
                              resources=resources)
        assert ssp.validate_ssp(path) == []
        validate_tree(etree.parse(str(path)).getroot(), "SystemStructureDescription.xsd")
    # the inline parameter sets are checked against the SSV schema too
    bad = etree.tostring(ssd_root(exported)).replace(b'value="200000.0"', b'value="2e5 N/m"')
    problems = ssp.validate_ssp(bad)
    assert len(problems) == 1 and "ssv:Real" in problems[0] and "xs:double" in problems[0]


def test_export_content_matches_the_fmus(exported, scenario, spring_fmu):
    from fmpy import read_model_description

    root = ssd_root(exported)
    with zipfile.ZipFile(exported) as zf:
        names = sorted(zf.namelist())
    # ra and rb are the same FMU file: stored once
    assert names == ["SystemStructure.ssd", "resources/ra.fmu", "resources/s.fmu"]
    comps = {c.get("name"): c for c in root.iterfind(".//ssd:Component", NS)}
    assert comps["rb"].get("source") == "resources/ra.fmu"
    md = read_model_description(str(spring_fmu), validate=False)
    kinds = {c.get("name"): (c.get("kind"), c.find("ssc:Real", NS).get("unit"))
             for c in comps["s"].iterfind("ssd:Connectors/ssd:Connector", NS)
             if c.find("ssc:Real", NS) is not None}
    expected = {v.name: (v.causality, v.unit) for v in md.modelVariables
                if v.causality in ("input", "output", "parameter") and v.type == "Real"}
    assert kinds == expected
    units = {u.get("name"): dict(u.find("ssc:BaseUnit", NS).attrib)
             for u in root.iterfind("ssd:Units/ssc:Unit", NS)}
    assert units["mm"] == {"m": "1", "factor": "0.001"}
    assert units["N"] == {"kg": "1", "m": "1", "s": "-2"}
    assert units["rad/s"] == {"s": "-1", "rad": "1"}
    pvals = {p.get("name"): float(p.find("ssv:Real", NS).get("value"))
             for p in comps["ra"].iterfind(".//ssv:Parameter", NS)}
    assert pvals == {"k": 3e5, "e": 1e-4, "speed": 900.0, "y_vel": -2e-3}
    conns = root.findall(".//ssd:Connection", NS)
    mm = [c for c in conns if c.get("endConnector") == "xb"][0]
    assert mm.get("suppressUnitConversion") == "true"
    assert mm.find("ssc:LinearTransformation", NS).attrib == {"factor": "1000.0"}
    off = [c for c in conns if c.get("endConnector") == "ya"][0]
    assert off.find("ssc:LinearTransformation", NS).attrib == {"offset": "1e-06"}
    de = root.find("ssd:DefaultExperiment", NS)
    assert (float(de.get("startTime")), float(de.get("stopTime"))) == (0.0, 0.002)
    ann = root.find("ssd:Annotations/ssc:Annotation", NS)
    assert ann.get("type") == "org.rotorcosim.scenario"
    assert ann.find("rc:Scenario/rc:Experiment", NS).get("step") == "1e-05"


def test_export_is_deterministic(scenario, exported, tmp_path):
    again = ssp.export_ssp(scenario, tmp_path / "again.ssp")
    assert again.read_bytes() == exported.read_bytes()


# ---------------------------------------------------------------------------
# round trips


def test_round_trip_restores_the_scenario(scenario, exported, spring_fmu, tmp_path):
    back = ssp.import_ssp(exported, builtins="rebuild", extract_dir=tmp_path)
    a, b = structure(scenario), structure(back)
    # the spring came from a file: it now comes from the package, byte for byte
    assert b["components"]["s"][0][0] == "resources/s.fmu"
    assert file_sha256(back.resolve_path(back.components["s"].fmu)) == file_sha256(spring_fmu)
    a["components"]["s"] = b["components"]["s"] = None
    assert a == b
    # default: every component from the package; everything else unchanged
    arch = ssp.import_ssp(exported, extract_dir=tmp_path)
    assert structure(arch, fmu=False) == structure(scenario, fmu=False)
    assert {c.fmu for c in arch.components.values()} == {"resources/ra.fmu", "resources/s.fmu"}
    assert all(not c.build for c in arch.components.values())
    # the imported scenario's text is an equivalent scenario file
    again = parse_scenario(arch.text, origin="x.toml", base_dir=arch.base_dir)
    assert structure(again) == structure(arch)


def test_round_trip_results_are_bit_identical(scenario, exported, reference_results, tmp_path):
    ref = reference_results
    assert ref.values.shape == (101, 6) and np.all(np.isfinite(ref.values))
    # the events act: ra's speed change shows in the spring force after 1 ms
    assert np.ptp(ref["s.fxa"]) > 0
    bare = ssp.export_ssd(scenario, tmp_path / "unpacked" / "SystemStructure.ssd")
    for imported in (ssp.import_ssp(exported, extract_dir=tmp_path),
                     ssp.import_ssp(exported, builtins="rebuild", extract_dir=tmp_path),
                     ssp.import_ssp(bare), ssp.import_ssp(bare.parent)):
        res = execute_scenario(imported, quiet=True)
        assert not res.partial, res.error
        assert res.names == ref.names
        assert np.array_equal(res.time, ref.time)
        assert np.array_equal(res.values, ref.values)


def test_reexport_of_an_import_is_byte_identical(exported, tmp_path):
    back = ssp.import_ssp(exported, builtins="rebuild", extract_dir=tmp_path)
    again = ssp.export_ssp(back, tmp_path / "again.ssp")
    assert again.read_bytes() == exported.read_bytes()


def test_jacobi_and_shipped_scenario_round_trip(spring_fmu, tmp_path):
    for scn in (make_scenario(spring_fmu, "jacobi"), load_scenario("jeffcott")):
        path = ssp.export_ssp(scn, tmp_path / f"{scn.name}-{scn.experiment.algorithm}.ssp")
        assert ssp.validate_ssp(path) == []
        back = ssp.import_ssp(path, builtins="rebuild", extract_dir=tmp_path)
        a, b = structure(scn), structure(back)
        for d in (a, b):
            d["components"].pop("s", None)
        assert a == b
        r0 = execute_scenario(scn, quiet=True)
        r1 = execute_scenario(ssp.import_ssp(path, extract_dir=tmp_path), quiet=True)
        assert not r0.partial and np.array_equal(r0.values, r1.values)


# ---------------------------------------------------------------------------
# a file written by another tool: no annotation, external .ssv, other conventions

VENDOR_SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="VendorRig" generationTool="Some Other Tool 4.2"
    generationDateAndTime="2024-05-01T12:00:00Z">
  <ssd:System name="Rig" description="two rotors and a coupling">
    <ssd:Connectors>
      <ssd:Connector name="monitor" kind="output"><ssc:Real unit="N"/></ssd:Connector>
    </ssd:Connectors>
    <ssd:ParameterBindings>
      <ssd:ParameterBinding>
        <ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="rig overrides">
            <ssv:Parameters>
              <ssv:Parameter name="left.k"><ssv:Real value="290000"/></ssv:Parameter>
              <ssv:Parameter name="right.c"><ssv:Real value="500"/></ssv:Parameter>
              <ssv:Parameter name="right.x_pos"><ssv:Real value="1e-5"/></ssv:Parameter>
            </ssv:Parameters>
          </ssv:ParameterSet>
        </ssd:ParameterValues>
      </ssd:ParameterBinding>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="left" source="fmus/jeffcott.fmu">
        <ssd:ElementGeometry x1="0" y1="0" x2="10" y2="10"/>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="params/left.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="right" type="application/x-fmu-sharedlibrary"
                     source="fmus/jeffcott.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="output"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="fx" kind="input"><ssc:Real unit="N"/>
            <ssd:ConnectorGeometry x="0" y="0.5"/></ssd:Connector>
          <ssd:Connector name="fy" kind="input"/>
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="coupling" source="fmus/coupling.fmu" implementation="any">
        <ssd:Connectors>
          <ssd:Connector name="xa" kind="input"/>
          <ssd:Connector name="ya" kind="input"/>
          <ssd:Connector name="xb" kind="input"><ssc:Real unit="mm"/></ssd:Connector>
          <ssd:Connector name="yb" kind="input"><ssc:Real unit="mm"/></ssd:Connector>
          <ssd:Connector name="fxa" kind="output"/>
          <ssd:Connector name="fya" kind="output"/>
          <ssd:Connector name="fxb" kind="output"/>
          <ssd:Connector name="fyb" kind="output"/>
        </ssd:Connectors>
        <ssd:Annotations>
          <ssc:Annotation type="com.example.tool.layout"><layout zoom="2"/></ssc:Annotation>
        </ssd:Annotations>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="left" startConnector="x" endElement="coupling"
                      endConnector="xa"/>
      <ssd:Connection startElement="coupling" startConnector="ya" endElement="left"
                      endConnector="y"/>
      <ssd:Connection startElement="right" startConnector="x" endElement="coupling"
                      endConnector="xb"/>
      <ssd:Connection startElement="right" startConnector="y" endElement="coupling"
                      endConnector="yb">
        <ssd:ConnectionGeometry pointsX="1 2" pointsY="3 4"/>
      </ssd:Connection>
      <ssd:Connection startElement="coupling" startConnector="fxa" endElement="left"
                      endConnector="fx"/>
      <ssd:Connection startElement="coupling" startConnector="fya" endElement="left"
                      endConnector="fy"/>
      <ssd:Connection startElement="coupling" startConnector="fxb" endElement="right"
                      endConnector="fx"/>
      <ssd:Connection startElement="coupling" startConnector="fyb" endElement="right"
                      endConnector="fy"/>
    </ssd:Connections>
    <ssd:SystemGeometry x1="0" y1="0" x2="100" y2="100"/>
  </ssd:System>
  <ssd:Units>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
    <ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit>
    <ssc:Unit name="N"><ssc:BaseUnit kg="1" m="1" s="-2"/></ssc:Unit>
  </ssd:Units>
  <ssd:DefaultExperiment startTime="0" stopTime="0.002"/>
  <ssd:Annotations>
    <ssc:Annotation type="com.example.tool.solver"><solver name="fixed"/></ssc:Annotation>
  </ssd:Annotations>
</ssd:SystemStructureDescription>
"""

VENDOR_SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    version="1.0" name="left rotor">
  <ssv:Parameters>
    <ssv:Parameter name="k"><ssv:Real value="310000"/></ssv:Parameter>
    <ssv:Parameter name="e"><ssv:Real value="0.125" unit="mm"/></ssv:Parameter>
    <ssv:Parameter name="speed"><ssv:Real value="900"/></ssv:Parameter>
    {extra}
  </ssv:Parameters>
  <ssv:Units>
    <ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit>
  </ssv:Units>
</ssv:ParameterSet>
"""

# the same system, written by hand as a scenario file
VENDOR_TOML = """
name = "VendorRig"
[experiment]
stop_time = 0.002
step = 1e-5
[components.left]
fmu = "fmus/jeffcott.fmu"
parameters = { k = 290000.0, e = 1.25e-4, speed = 900.0 }
[components.right]
fmu = "fmus/jeffcott.fmu"
parameters = { c = 500.0 }
[components.coupling]
fmu = "fmus/coupling.fmu"
[initial]
"right.x_pos" = 1e-5
[[connections]]
from = "left.x"
to = "coupling.xa"
[[connections]]
from = "left.y"
to = "coupling.ya"
[[connections]]
from = "right.x"
to = "coupling.xb"
factor = 1000.0
[[connections]]
from = "right.y"
to = "coupling.yb"
factor = 1000.0
[[connections]]
from = "coupling.fxa"
to = "left.fx"
[[connections]]
from = "coupling.fya"
to = "left.fy"
[[connections]]
from = "coupling.fxb"
to = "right.fx"
[[connections]]
from = "coupling.fyb"
to = "right.fy"
"""


@pytest.fixture()
def vendor(tmp_path, spring_fmu, exported):
    """A hand-written, third-party style unpacked SSP folder."""
    folder = tmp_path / "vendor"
    (folder / "fmus").mkdir(parents=True)
    (folder / "params").mkdir()
    with zipfile.ZipFile(exported) as zf:
        (folder / "fmus" / "jeffcott.fmu").write_bytes(zf.read("resources/ra.fmu"))
    shutil.copyfile(spring_fmu, folder / "fmus" / "coupling.fmu")
    (folder / "system.ssd").write_text(VENDOR_SSD)
    (folder / "params" / "left.ssv").write_text(VENDOR_SSV.format(extra=""))
    return folder


def test_third_party_ssd_imports_and_runs(vendor):
    assert ssp.validate_ssp(vendor / "system.ssd") == []
    assert ssp.validate_ssp(vendor / "params" / "left.ssv") == []
    scn = ssp.import_ssp(vendor / "system.ssd", step=1e-5)
    assert scn.name == "VendorRig" and scn.description == "two rotors and a coupling"
    assert list(scn.components) == ["left", "right", "coupling"]
    # component-level .ssv, overridden by the system-level binding (left.k); the
    # eccentricity was given in mm and is converted to the FMU's unit (m)
    assert dict(scn.components["left"].parameters) == {"k": 290000.0, "e": 1.25e-4,
                                                       "speed": 900.0}
    assert dict(scn.components["right"].parameters) == {"c": 500.0}
    assert dict(scn.initial) == {"right.x_pos": 1e-5}  # a state start value, not a parameter
    conns = {(c.source, c.target): (c.factor, c.offset) for c in scn.connections}
    # start/end written output->input or input->output: the data flows output -> input
    assert conns[("left.y", "coupling.ya")] == (None, 0.0)
    # m -> mm converted automatically from the ssd:Units
    assert conns[("right.x", "coupling.xb")] == (1000.0, 0.0)
    assert (scn.experiment.stop_time, scn.experiment.step) == (0.002, 1e-5)
    assert scn.experiment.algorithm == "gauss-seidel"
    res = execute_scenario(scn, quiet=True)
    assert not res.partial, res.error
    by_hand = parse_scenario(VENDOR_TOML, origin="vendor.toml", base_dir=vendor)
    ref = execute_scenario(by_hand, quiet=True)
    assert res.names == ref.names and np.array_equal(res.values, ref.values)
    assert np.max(np.abs(res["left.x"])) > 1e-7  # the unbalance drives the rig
    # the same files packed as an .ssp (the .ssv inside the archive)
    packed = vendor.parent / "vendor.ssp"
    with zipfile.ZipFile(packed, "w") as zf:
        for f in sorted(vendor.rglob("*")):
            if f.is_file():
                rel = f.relative_to(vendor).as_posix()
                zf.write(f, "SystemStructure.ssd" if rel == "system.ssd" else rel)
    assert ssp.validate_ssp(packed) == []
    scn2 = ssp.import_ssp(packed, step=1e-5, extract_dir=vendor.parent / "x")
    assert structure(scn2) == structure(scn)
    assert np.array_equal(execute_scenario(scn2, quiet=True).values, ref.values)


STIFF_SSV = """<ssv:ParameterSet version="1.0" name="stiffness"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>
    <ssv:Parameter name="k_s"><ssv:Real value="0.25" unit="N/mm"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""


def test_third_party_parameter_set_inside_the_fmu(vendor):
    """sourceBase="component": the .ssv is resolved inside the component's FMU."""
    with zipfile.ZipFile(vendor / "fmus" / "coupling.fmu", "a") as zf:
        zf.writestr("resources/stiff.ssv", STIFF_SSV)
    end = '<ssd:Connector name="fyb" kind="output"/>\n        </ssd:Connectors>'
    assert VENDOR_SSD.count(end) == 1
    (vendor / "system.ssd").write_text(VENDOR_SSD.replace(
        end, end + '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/stiff.ssv" '
                   'sourceBase="component"/></ssd:ParameterBindings>'))
    scn = ssp.import_ssp(vendor / "system.ssd", step=1e-5)
    # 0.25 N/mm = 250 N/m ('N/mm' has no ssc:Unit here: read from the unit string)
    assert scn.components["coupling"].parameters["k_s"] == pytest.approx(250.0, rel=1e-15)


def test_third_party_parameter_precedence_and_unmatched_names(vendor):
    (vendor / "params" / "left.ssv").write_text(VENDOR_SSV.format(
        extra='<ssv:Parameter name="bearing_preload"><ssv:Real value="1"/></ssv:Parameter>'))
    with pytest.raises(ssp.SSPError) as exc:
        ssp.import_ssp(vendor / "system.ssd", step=1e-5)
    msg = str(exc.value)
    assert msg.startswith(f"{vendor / 'params' / 'left.ssv'}: Component left: "
                          "ParameterBinding 1: Parameter bearing_preload: 'bearing_preload' "
                          "is not a variable of left")
    scn = ssp.import_ssp(vendor / "system.ssd", step=1e-5, unmatched="ignore")
    assert "bearing_preload" not in scn.components["left"].parameters
    # a value in a unit of another dimension
    (vendor / "params" / "left.ssv").write_text(VENDOR_SSV.format(extra="").replace(
        'value="0.125" unit="mm"', 'value="0.125" unit="kg"'))
    msg = one_line_error(ssp.import_ssp, vendor / "system.ssd", step=1e-5)
    assert msg == (f"{vendor / 'params' / 'left.ssv'}: Component left: ParameterBinding 1: "
                   "Parameter e: unit 'kg' cannot be converted to 'm' (different dimensions)")
    (vendor / "params" / "left.ssv").write_text(VENDOR_SSV.format(extra=""))
    # the time span must be a whole number of steps; the error names the SSD element
    msg = one_line_error(ssp.import_ssp, vendor / "system.ssd", step=3e-5)
    assert msg.startswith(f"{vendor / 'system.ssd'}: DefaultExperiment stopTime: expected a "
                          "whole number of steps of 3e-05 s")


def test_third_party_without_step_asks_for_it(vendor):
    with pytest.raises(ssp.SSPError) as exc:
        ssp.import_ssp(vendor / "system.ssd")
    msg = str(exc.value)
    assert msg.startswith(f"{vendor / 'system.ssd'}: DefaultExperiment: SSP 1.0 has no "
                          "communication step")
    assert "step=" in msg and "--step" in msg and "\n" not in msg
    # explicit values override the file
    scn = ssp.import_ssp(vendor / "system.ssd", step=2e-5, stop_time=0.004,
                         algorithm="jacobi")
    assert (scn.experiment.step, scn.experiment.stop_time, scn.experiment.algorithm) == (
        2e-5, 0.004, "jacobi")


# ---------------------------------------------------------------------------
# errors: one line, naming the file and the element


def one_line_error(call, *args, **kwargs) -> str:
    with pytest.raises(ssp.SSPError) as exc:
        call(*args, **kwargs)
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def line_of(snippet: str, text: str = VENDOR_SSD) -> int:
    return text[:text.index(snippet)].count("\n") + 1


def rewrite_ssp(src: Path, dest: Path, *, drop=(), replace=None) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w") as zout:
        for n in zin.namelist():
            if n in drop:
                continue
            data = zin.read(n)
            if n == "SystemStructure.ssd" and replace is not None:
                data = replace(data)
            zout.writestr(n, data)
    return dest


def test_missing_fmu_in_ssp(exported, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rewrite_ssp(exported, tmp_path / "broken.ssp", drop=("resources/s.fmu",))
    msg = one_line_error(ssp.import_ssp, "broken.ssp", extract_dir=tmp_path / "x")
    assert msg == ("broken.ssp/SystemStructure.ssd: Component s: source 'resources/s.fmu' "
                   "not found in broken.ssp")


def test_connection_to_missing_connector(vendor, monkeypatch):
    monkeypatch.chdir(vendor)
    text = VENDOR_SSD.replace('endElement="coupling"\n                      endConnector="xa"',
                              'endElement="coupling"\n                      endConnector="x_r"')
    Path("system.ssd").write_text(text)
    msg = one_line_error(ssp.import_ssp, "system.ssd", step=1e-5)
    assert msg == ("system.ssd: Connection left.x -> coupling.x_r: no connector 'x_r' on "
                   "coupling")
    # a component without declared connectors is checked against its FMU's variables
    Path("system.ssd").write_text(VENDOR_SSD.replace('startConnector="x" endElement="coupling"',
                                                     'startConnector="xx" endElement="coupling"'))
    msg = one_line_error(ssp.import_ssp, "system.ssd", step=1e-5)
    assert msg == ("system.ssd: Connection left.xx -> coupling.xa: no connector 'xx' on "
                   "left; did you mean 'x'?")


def test_malformed_xml(vendor, monkeypatch):
    monkeypatch.chdir(vendor)
    Path("system.ssd").write_text(VENDOR_SSD.replace("</ssd:Elements>", "</ssd:Element>"))
    msg = one_line_error(ssp.import_ssp, "system.ssd", step=1e-5)
    assert msg.startswith(f"system.ssd: line {line_of('</ssd:Elements>')}: malformed XML: ")
    assert "ending tag mismatch" in msg
    Path("params/left.ssv").write_text(VENDOR_SSV.format(extra="<ssv:Parameter"))
    Path("system.ssd").write_text(VENDOR_SSD)
    msg = one_line_error(ssp.import_ssp, "system.ssd", step=1e-5)
    assert msg.startswith("params/left.ssv: line ") and "malformed XML" in msg


def test_schema_violation_and_unsupported_elements(vendor, monkeypatch):
    monkeypatch.chdir(vendor)
    Path("system.ssd").write_text(VENDOR_SSD.replace('name="xa" kind="input"',
                                                     'name="xa" kind="sideways"'))
    msg = one_line_error(ssp.import_ssp, "system.ssd", step=1e-5)
    line = line_of('name="xa"')
    assert msg.startswith(f"system.ssd: line {line}: does not conform to the SSP 1.0 schema: "
                          "Element 'ssd:Connector', attribute 'kind': [facet 'enumeration']")
    Path("system.ssd").write_text(VENDOR_SSD.replace(
        '<ssd:Connection startElement="left" startConnector="x" endElement="coupling"',
        '<ssd:Connection startConnector="monitor" endElement="coupling"'))
    msg = one_line_error(ssp.import_ssp, "system.ssd", step=1e-5)
    assert msg == ("system.ssd: Connection monitor -> coupling.xa: connections to the "
                   "system's own connectors are not supported; connect the component "
                   "connectors directly")
    Path("system.ssd").write_text(VENDOR_SSD.replace('name="xa" kind="input"',
                                                     'name="xa" kind="output"'))
    msg = one_line_error(ssp.import_ssp, "system.ssd", step=1e-5)
    assert msg == ("system.ssd: Component coupling: Connector xa: kind 'output' does not match "
                   "the FMU's causality 'input'")


def test_archive_errors(tmp_path, exported, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("notzip.ssp").write_text("hello")
    assert one_line_error(ssp.import_ssp, "notzip.ssp") == (
        "notzip.ssp: not a zip archive (an .ssp must be a zip file)")
    rewrite_ssp(exported, tmp_path / "nossd.ssp", drop=("SystemStructure.ssd",))
    assert one_line_error(ssp.import_ssp, "nossd.ssp").startswith(
        "nossd.ssp: no SystemStructure.ssd in the archive")
    assert ssp.validate_ssp("nossd.ssp") == ["nossd.ssp: no SystemStructure.ssd in the archive"]
    rewrite_ssp(exported, tmp_path / "bad.ssp",
                replace=lambda d: d.replace(b'stepRatio="2"', b'stepRatio="two"'))
    assert one_line_error(ssp.import_ssp, "bad.ssp", extract_dir=tmp_path / "x") == (
        "bad.ssp/SystemStructure.ssd: Annotation org.rotorcosim.scenario: Component rb: "
        "stepRatio: expected an integer, found 'two'")


def test_export_rejects_a_value_given_twice(spring_fmu, tmp_path):
    text = SCENARIO.format(algorithm="jacobi", order="").replace(
        '"ra.y_vel" = -2e-3', '"ra.y_vel" = -2e-3\n"ra.e" = 2e-4')
    scn = parse_scenario(text, origin="twice.toml", base_dir=spring_fmu.parent)
    msg = one_line_error(ssp.export_ssp, scn, tmp_path / "twice.ssp")
    assert msg.startswith('twice.toml: initial."ra.e": ra.e is set both in '
                          "components.ra.parameters and in [initial]")
    assert not (tmp_path / "twice.ssp").exists()
