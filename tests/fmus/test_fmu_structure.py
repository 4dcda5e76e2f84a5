"""ModelStructure of the builtin FMUs: dependencies equal the CasADi sparsity of the outputs.

For every builtin component the test evaluates ``g`` on fresh symbols, takes the
structural Jacobian of each output with respect to inputs, parameters, states and
discrete states, and compares the names of the nonzero columns with the
variables the FMU's ``InitialUnknowns`` (and, for inputs only, ``Outputs``) list.
"""

import casadi as ca
import pytest
from fmpy import read_model_description

from rotorcosim.fmus import build_fmu
from rotorcosim.models.registry import builtin_component, builtin_names


def _sparsity_names(component):
    """``{output: {"inputs": names, "knowns": names}}`` from ca.jacobian of g."""
    t, x, xd, u, p = component.symbols()
    y = component.g(t, x, xd, u, p)
    blocks = [("inputs", u, component.inputs), ("parameters", p, component.parameters),
              ("states", x, component.states), ("discrete_states", xd, component.discrete_states)]
    out = {}
    for k, o in enumerate(component.outputs):
        names = {}
        for kind, sym, decl in blocks:
            if sym.numel() == 0:
                names[kind] = set()
                continue
            jac = ca.jacobian(y[k], sym).sparsity()
            names[kind] = {decl[j].name for j in range(sym.numel()) if jac.has_nz(0, j)}
        out[o.name] = names
    return out


@pytest.mark.parametrize("name", builtin_names())
def test_dependencies_match_casadi_sparsity(name):
    component = builtin_component(name)
    md = read_model_description(str(build_fmu(component)))
    expected = _sparsity_names(component)
    initial = {u.variable.name: {d.name for d in u.dependencies} for u in md.initialUnknowns}
    outputs = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert set(initial) == set(expected) == set(outputs)
    for out, kinds in expected.items():
        assert initial[out] == set().union(*kinds.values()), out
        assert outputs[out] == kinds["inputs"], out
        # the InitialUnknown dependencies name only knowns at initialization
        causal = {v.name: (v.causality, v.initial) for v in md.modelVariables}
        assert all(causal[n][0] == "input" or causal[n][1] == "exact" for n in initial[out])


def test_dependencies_are_not_trivial():
    """The sparsity is used, not 'all knowns' or 'nothing': tdb's outputs differ."""
    md = read_model_description(str(build_fmu(builtin_component("tdb"))))
    initial = {u.variable.name: {d.name for d in u.dependencies} for u in md.initialUnknowns}
    assert initial["x_b"] == {"ring_x"}  # the ring position output reads its state only
    assert {"x_r", "y_r", "clearance"} <= initial["fx"]
    sizes = {len(d) for d in initial.values()}
    assert len(sizes) > 2
    n_known = sum(1 for v in md.modelVariables if v.causality in ("input", "parameter")
                  or v.initial == "exact")
    assert max(sizes) < n_known
