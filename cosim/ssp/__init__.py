"""SSP 1.0 import and export of co-simulation systems.

An SSP (System Structure and Parameterization, Modelica Association, 1.0)
package is a zip file holding ``SystemStructure.ssd`` -- components,
connectors, connections, parameter values, units, default experiment -- and
the component FMUs under ``resources/``. This module writes a scenario's
system as ``.ssp`` (or a bare ``.ssd``) and reads ``.ssp`` / ``.ssd`` files
of any tool back into a :class:`~rotorcosim.cosim.scenario.Scenario`.

What SSP has no element for (communication step, master algorithm and
order, step ratios, builtin component names and build options, events,
which bound values are initial values, recorded outputs, summary and plot
settings) is stored in one ``ssc:Annotation`` of type
``org.rotorcosim.scenario`` on the root element, so a round trip
scenario -> .ssp -> scenario is lossless. The standard elements are
authoritative: a value edited in another tool (a parameter binding, the
stop time, a connection) is what the import uses. Every mapping is listed in
``docs/ssp.md``.

Every problem raises :class:`SSPError` (a
:class:`~rotorcosim.cosim.scenario.ScenarioError`), whose ``str`` is one line
naming the file and the element::

    system.ssd: Connection rotor.x_tdb -> tdb.x_r: no connector 'x_r' on tdb

Example
-------
>>> from rotorcosim.cosim.ssp import validate_ssp
>>> validate_ssp(b'<ssd:SystemStructureDescription xmlns:ssd='
...              b'"http://ssp-standard.org/SSP1/SystemStructureDescription" '
...              b'version="1.0" name="s"><ssd:System name="s"/>'
...              b'</ssd:SystemStructureDescription>')
[]
>>> from rotorcosim.cosim.ssp import export_ssp, import_ssp   # doctest: +SKIP
>>> export_ssp("jeffcott", "jeffcott.ssp")                   # doctest: +SKIP
PosixPath('jeffcott.ssp')
>>> import_ssp("jeffcott.ssp").experiment.step              # doctest: +SKIP
1e-05
"""

from .common import (  # noqa: F401
                         ANNOTATION_TYPE,
                         FMU_TYPE,
                         NS_SCENARIO,
                         NS_SSC,
                         NS_SSD,
                         NS_SSV,
                         PARAMETER_SET_TYPE,
                         SSD_NAME,
                         SSPError,
                         validate_ssp,
)
from .export import Resources, export_ssd, export_ssp  # noqa: F401
from .importer import Builtins, Unmatched, import_ssp  # noqa: F401

__all__ = [
    "SSPError", "export_ssp", "export_ssd", "import_ssp", "validate_ssp",
    "ANNOTATION_TYPE", "NS_SSD", "NS_SSC", "NS_SSV", "NS_SCENARIO",
]
