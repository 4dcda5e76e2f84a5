"""Shared pieces of the SSP 1.0 support: namespaces, errors, units, schema validation.

The constants and namespaces of SSP 1.0 and of the ``org.rotorcosim.scenario``
annotation, :class:`SSPError`, the unit and typed-value helpers used by both
:mod:`rotorcosim.cosim.ssp.export` and :mod:`rotorcosim.cosim.ssp.importer`, and
:func:`validate_ssp`. The public names are re-exported by
:mod:`rotorcosim.cosim.ssp`.

Example
-------
>>> from rotorcosim.cosim.ssp.common import NS_SSD, validate_ssp
>>> validate_ssp(f'<ssd:SystemStructureDescription xmlns:ssd="{NS_SSD}" version="1.0" '
...              'name="s"><ssd:System name="s"/></ssd:SystemStructureDescription>'.encode())
[]
"""

from __future__ import annotations

import functools
import math
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any, Callable, Mapping

from lxml import etree

from ..scenario import ScenarioError

__all__ = [
    "SSPError", "validate_ssp", "ANNOTATION_TYPE", "NS_SSD", "NS_SSC", "NS_SSV", "NS_SCENARIO",
    "FMU_TYPE", "PARAMETER_SET_TYPE", "SSD_NAME",
]

NS_SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
NS_SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
NS_SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
#: namespace of the elements inside the ``org.rotorcosim.scenario`` annotation
NS_SCENARIO = "http://rotorcosim.org/SSP/Scenario/1.0"
ANNOTATION_TYPE = "org.rotorcosim.scenario"
FMU_TYPE = "application/x-fmu-sharedlibrary"
PARAMETER_SET_TYPE = "application/x-ssp-parameter-set"
SSD_NAME = "SystemStructure.ssd"
_NSMAP = {"ssd": NS_SSD, "ssc": NS_SSC, "ssv": NS_SSV}
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


class SSPError(ScenarioError):
    """An SSP/SSD/SSV file is invalid, unsupported or cannot be written.

    ``str(err)`` is one line: ``"<file>: <element>: <what was expected and found>"``.
    """


# public home: tracebacks and pickles name the module users import it from
SSPError.__module__ = "rotorcosim.cosim.ssp"


# ---------------------------------------------------------------------------
# units


@dataclass(frozen=True)
class _Unit:
    """A unit as SI base-unit exponents; ``value_SI = factor * value + offset``."""

    exponents: tuple[int, ...]
    factor: float = 1.0
    offset: float = 0.0

    @classmethod
    def from_element(cls, base) -> "_Unit":
        """From an ``ssc:BaseUnit`` (or FMI ``BaseUnit``) element."""
        return cls(tuple(int(base.get(b, 0)) for b in _BASE), float(base.get("factor", 1.0)),
                   float(base.get("offset", 0.0)))

    @classmethod
    def from_fmi(cls, base) -> "_Unit":
        """From fmpy's ``BaseUnit`` object."""
        return cls(tuple(int(getattr(base, b) or 0) for b in _BASE),
                   float(base.factor if base.factor is not None else 1.0),
                   float(base.offset if base.offset is not None else 0.0))

    @classmethod
    def parse(cls, name: str) -> "_Unit | None":
        """From a unit string read by :func:`rotorcosim.fmus.units.parse_unit`."""
        try:
            from ...fmus.units import parse_unit

            info = parse_unit(name)
        except (ImportError, ValueError):
            return None
        return cls(tuple(int(info.exponents.get(b, 0)) for b in _BASE), float(info.factor))

    def attributes(self) -> dict[str, str]:
        attrs = {b: str(e) for b, e in zip(_BASE, self.exponents) if e}
        if self.factor != 1.0:
            attrs["factor"] = repr(self.factor)
        if self.offset != 0.0:
            attrs["offset"] = repr(self.offset)
        return attrs


def _conversion(src: _Unit, dst: _Unit) -> tuple[float, float] | None:
    """``(a, b)`` with ``value_dst = a * value_src + b``, or ``None`` if dimensions differ."""
    if src.exponents != dst.exponents:
        return None
    return src.factor / dst.factor, (src.offset - dst.offset) / dst.factor


def _fmu_units(path: Path) -> dict[str, _Unit]:
    """The ``UnitDefinitions`` of an FMU's model description."""
    from fmpy import read_model_description

    md = read_model_description(str(path), validate=False)
    return {u.name: _Unit.from_fmi(u.baseUnit) for u in md.unitDefinitions
            if u.baseUnit is not None}


def _read_units(parent, ns_parent: str) -> dict[str, _Unit]:
    out = {}
    for u in parent.findall(f"{{{ns_parent}}}Units/{{{NS_SSC}}}Unit"):
        base = u.find(_q(NS_SSC, "BaseUnit"))
        if base is not None:
            out[u.get("name")] = _Unit.from_element(base)
    return out


# ---------------------------------------------------------------------------
# schema validation


@functools.lru_cache(maxsize=1)
def _schema() -> etree.XMLSchema:
    """The SSP 1.0 SSD and SSV schemas shipped with fmpy, as one validator."""
    import fmpy

    folder = Path(fmpy.__file__).parent / "ssp" / "schema"
    if not (folder / "SystemStructureDescription.xsd").is_file():  # pragma: no cover
        raise RuntimeError(f"SSP 1.0 schema files not found in {folder} (fmpy installation)")
    bundle = (
        '<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema">'
        f'<xs:import namespace="{NS_SSD}" schemaLocation="SystemStructureDescription.xsd"/>'
        f'<xs:import namespace="{NS_SSV}" schemaLocation="SystemStructureParameterValues.xsd"/>'
        "</xs:schema>"
    )
    doc = etree.fromstring(bundle.encode(), base_url=(folder / "bundle.xsd").as_uri())
    return etree.XMLSchema(doc)


def _pretty(message: str) -> str:
    """``{namespace}Tag`` -> ``ssd:Tag`` in schema messages."""
    for prefix, ns in (*_NSMAP.items(), ("rc", NS_SCENARIO)):
        message = message.replace(f"{{{ns}}}", f"{prefix}:")
    return message


def _schema_problems(root) -> list[str]:
    schema = _schema()
    if schema.validate(root):
        return []
    return [f"line {e.line}: {_pretty(e.message)}" for e in schema.error_log]


_ROOTS = {".ssd": _q(NS_SSD, "SystemStructureDescription"), ".ssv": _q(NS_SSV, "ParameterSet")}


def validate_ssp(source: str | os.PathLike | bytes) -> list[str]:
    """Check a ``.ssp``, ``.ssd`` or ``.ssv`` against the SSP 1.0 XML schema.

    Parameters
    ----------
    source:
        A file path, or the XML text of an SSD or SSV as bytes. For an
        ``.ssp`` archive its ``SystemStructure.ssd`` and every ``.ssv`` in it
        are checked. Inline ``ssv:ParameterSet`` elements in an SSD are
        checked against the parameter-values schema too.

    Returns
    -------
    list of str
        The problems, ``"<file>: line N: <message>"``; empty if valid.

    Example
    -------
    >>> problems = validate_ssp(b'<ssd:SystemStructureDescription xmlns:ssd='
    ...     b'"http://ssp-standard.org/SSP1/SystemStructureDescription" '
    ...     b'version="2.0" name="s"><ssd:System name="s"/></ssd:SystemStructureDescription>')
    >>> problems[0][:78]
    "<bytes>: line 1: Element 'ssd:SystemStructureDescription', attribute 'version'"
    """
    if isinstance(source, (bytes, bytearray)):
        return _validate_bytes(bytes(source), "<bytes>", None)
    path = Path(source)
    if not path.is_file():
        return [f"{path}: file not found"]
    if path.suffix.lower() == ".ssp" or zipfile.is_zipfile(path):
        try:
            zf = zipfile.ZipFile(path)
        except zipfile.BadZipFile:
            return [f"{path}: not a zip archive (an .ssp must be a zip file)"]
        with zf:
            names = zf.namelist()
            if SSD_NAME not in names:
                return [f"{path}: no {SSD_NAME} in the archive"]
            problems = []
            for n in names:
                suffix = PurePosixPath(n).suffix.lower()
                if suffix in _ROOTS:
                    problems += _validate_bytes(zf.read(n), f"{path}/{n}", _ROOTS[suffix])
            return problems
    return _validate_bytes(path.read_bytes(), str(path), _ROOTS.get(path.suffix.lower()))


def _parser() -> etree.XMLParser:
    """No external entities, no network: SSP files may come from anywhere."""
    return etree.XMLParser(resolve_entities=False, no_network=True)


def _validate_bytes(data: bytes, origin: str, root_tag: str | None) -> list[str]:
    try:
        root = etree.fromstring(data, _parser())
    except etree.XMLSyntaxError as exc:
        return [f"{origin}: line {exc.lineno}: malformed XML ({exc.msg})"]
    if root_tag is not None and root.tag != root_tag:
        return [f"{origin}: line {root.sourceline}: expected root element {root_tag}, "
                f"found {root.tag}"]
    return [f"{origin}: {p}" for p in _schema_problems(root)]


# ---------------------------------------------------------------------------
# typed values inside our annotation (build options, summary options)


def _put_value(parent, value: Any, where: str, name: str | None = None):
    attrs = {} if name is None else {"name": name}
    if isinstance(value, bool):
        attrs.update(type="boolean", value="true" if value else "false")
    elif isinstance(value, int):
        attrs.update(type="integer", value=str(value))
    elif isinstance(value, float):
        if not math.isfinite(value):
            raise SSPError(where, "", f"expected a finite number, found {value!r}")
        attrs.update(type="real", value=repr(value))
    elif isinstance(value, str):
        attrs.update(type="string", value=value)
    elif isinstance(value, (list, tuple)):
        attrs["type"] = "array"
    elif isinstance(value, Mapping):
        attrs["type"] = "table"
    else:
        raise SSPError(where, "", f"cannot store a {type(value).__name__} value "
                                  f"({value!r}) in the SSP annotation")
    el = etree.SubElement(parent, _q(NS_SCENARIO, "Value"), attrs)
    if attrs["type"] == "array":
        for item in value:
            _put_value(el, item, where)
    elif attrs["type"] == "table":
        for k, v in value.items():
            _put_value(el, v, where, str(k))
    return el


def _get_value(el, err: Callable[[str], SSPError]) -> Any:
    kind = el.get("type")
    raw = el.get("value")
    try:
        if kind == "boolean":
            if raw not in ("true", "false"):
                raise ValueError(raw)
            return raw == "true"
        if kind == "integer":
            return int(raw)
        if kind == "real":
            return float(raw)
        if kind == "string":
            if raw is None:
                raise ValueError(raw)
            return raw
    except (TypeError, ValueError):
        raise err(f"Value {el.get('name', '')!r}: expected a {kind} value, found "
                  f"{raw!r}") from None
    if kind == "array":
        return [_get_value(c, err) for c in el.findall(_q(NS_SCENARIO, "Value"))]
    if kind == "table":
        return _get_table(el, err)
    raise err(f"Value {el.get('name', '')!r}: expected type boolean, integer, real, string, "
              f"array or table, found {kind!r}")


def _get_table(el, err) -> dict[str, Any]:
    out = {}
    for c in el.findall(_q(NS_SCENARIO, "Value")):
        if c.get("name") is None:
            raise err("Value: a table entry needs a name")
        out[c.get("name")] = _get_value(c, err)
    return out
