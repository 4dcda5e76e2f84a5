"""CasADi -> C for one component: the one-step map, outputs and discrete update.

The generated C holds only the component's numerics; everything FMI lives in
the shared wrapper in ``c/`` (FMI API in ``fmi2_wrapper.c`` / ``fmi3_wrapper.c``, numerics in
``rc_model.c``). ``model_config.h`` carries sizes,
value-reference layout, start values and names.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import casadi as ca

from ..models.component import Component
from ..models.simulate import rk4_quiet_step_function, rk4_step_function

__all__ = ["GeneratedCode", "generate", "Method", "CodegenError", "output_derivative_function"]

Method = Literal["rk4", "implicit-euler", "trapezoidal"]


class CodegenError(RuntimeError):
    """CasADi produced C that cannot be compiled (e.g. an ``#error`` directive)."""


@dataclass(frozen=True)
class GeneratedCode:
    casadi_c: str
    casadi_h: str
    config_h: str


def model_identifier(component: Component) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", component.name)


def _implicit_functions(c: Component, theta: float):
    """Residual ``r(x1) = x1 - x0 - h (theta f1 + (1-theta) f0)`` and ``dr/dx1``."""
    t, x0, xd, u, p = c.symbols()
    S = ca.SX if c.sym == "SX" else ca.MX
    x1 = S.sym("x1", c.n_x)
    du = S.sym("du", c.n_u)
    h = S.sym("h")
    f0 = c.f(t, x0, xd, u, p)
    f1 = c.f(t + h, x1, xd, u + h * du, p)
    r = x1 - x0 - h * (theta * f1 + (1 - theta) * f0)
    J = ca.densify(ca.jacobian(r, x1))
    args = [t, x0, x1, xd, u, du, p, h]
    names = ["t", "x0", "x1", "xd", "u", "du", "p", "h"]
    return (ca.Function("implicit_res", args, [r], names, ["r"]),
            ca.Function("implicit_jac", args, [J], names, ["J"]))


def output_derivative_function(c: Component) -> ca.Function:
    """``dy = dout(t, x, xd, u, du, p)``: the exact time derivative of the outputs.

    Along the trajectory ``der(x) = f`` with inputs moving at ``du`` and discrete
    states held between clock ticks: ``dy/dt = dg/dt + dg/dx f + dg/du du``.
    """
    t, x, xd, u, p = c.symbols()
    S = ca.SX if c.sym == "SX" else ca.MX
    du = S.sym("du", c.n_u)
    y = c.g(t, x, xd, u, p)
    dy = ca.jtimes(y, t, S.ones(1, 1))
    if c.n_x:
        dy = dy + ca.jtimes(y, x, c.f(t, x, xd, u, p))
    if c.n_u:
        dy = dy + ca.jtimes(y, u, du)
    return ca.Function(f"{c.name}_dout", [t, x, xd, u, du, p], [dy],
                       ["t", "x", "xd", "u", "du", "p"], ["dy"])


def _c_array(values, ctype="double"):
    if not values:
        return "{0}"
    items = []
    for v in values:
        if ctype == "double":
            if math.isinf(v):
                items.append("HUGE_VAL" if v > 0 else "-HUGE_VAL")
            else:
                items.append(repr(float(v)))
        else:
            items.append(str(int(v)))
    return "{" + ", ".join(items) + "}"


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def generate(component: Component, *, guid: str, method: Method = "rk4",
             n_substeps: int = 10, max_step: float = 0.0, quiet_substeps: int = 0,
             newton_max_iter: int = 20, newton_rtol: float = 1e-10,
             newton_atol: float = 1e-10) -> GeneratedCode:
    """Generate the CasADi C code and the model configuration header."""
    c = component
    mid = model_identifier(c)
    if method == "rk4":
        step = rk4_step_function(c)
        funcs = {"step": step}
        if c.f_quiet is not None:  # dormant laws: a cheaper substep wherever all are zero
            funcs["step_quiet"] = rk4_quiet_step_function(c)
            funcs["guard"] = c.guard
    elif method in ("implicit-euler", "trapezoidal"):
        res, jac = _implicit_functions(c, 1.0 if method == "implicit-euler" else 0.5)
        funcs = {"res": res, "jac": jac}
    else:
        raise ValueError(f"{c.name}: method must be 'rk4', 'implicit-euler' or 'trapezoidal', "
                         f"found {method!r}")
    funcs["out"] = c.g
    funcs["upd"] = c.h
    funcs["dout"] = output_derivative_function(c)
    cg = ca.CodeGenerator("model_casadi.c", {"with_header": False, "casadi_int": "long long int",
                                               "casadi_real": "double", "verbose": False})
    sz = {"arg": 0, "res": 0, "iw": 0, "w": 0}
    for key, fun in funcs.items():
        named = _renamed(fun, f"{mid}_{key}")
        cg.add(named)
        sz["arg"] = max(sz["arg"], named.sz_arg())
        sz["res"] = max(sz["res"], named.sz_res())
        sz["iw"] = max(sz["iw"], named.sz_iw())
        sz["w"] = max(sz["w"], named.sz_w())
    code_c = cg.dump()
    code_h = _header(cg, mid, list(funcs))
    if "#error" in code_c:
        line = next(ln for ln in code_c.splitlines() if "#error" in ln)
        raise CodegenError(f"{c.name}: CasADi generated C with an #error directive: {line.strip()}")

    real_names = ([q.name for q in c.parameters] + [i.name for i in c.inputs]
                  + [o.name for o in c.outputs] + [s.name for s in c.states]
                  + [s.name for s in c.discrete_states])
    clock_param = c.index("parameters", c.clock.period_parameter) if c.clock else -1
    cfg = f"""/* Generated by rotorcosim for component '{c.name}'. Sizes, layout and start values only. */
#ifndef MODEL_CONFIG_H
#define MODEL_CONFIG_H
#include <math.h>
#define MODEL_IDENTIFIER_STRING {_c_string(mid)}
#define MODEL_GUID {_c_string(guid)}
#define N_P {c.n_p}
#define N_U {c.n_u}
#define N_Y {c.n_y}
#define N_X {c.n_x}
#define N_XD {c.n_xd}
#define HAS_CLOCK {1 if c.clock else 0}
#define CLOCK_PARAM {clock_param}
#define N_SUBSTEPS_DEFAULT {int(n_substeps)}
#define RC_MAX_STEP {float(max_step)!r}
#define RC_QUIET_SUBSTEPS {int(quiet_substeps)}
#define RC_IMPLICIT {0 if method == "rk4" else 1}
#define RC_HAS_QUIET {1 if "step_quiet" in funcs else 0}
#define RC_N_GUARD {c.guard.numel_out(0) if "guard" in funcs else 0}
#define RC_NEWTON_MAX_ITER {int(newton_max_iter)}
#define RC_NEWTON_RTOL {float(newton_rtol)!r}
#define RC_NEWTON_ATOL {float(newton_atol)!r}
#define RC_SZ_ARG {sz["arg"]}
#define RC_SZ_RES {sz["res"]}
#define RC_SZ_IW {sz["iw"]}
#define RC_SZ_W {sz["w"]}
#define RC_OUT {mid}_out
#define RC_UPD {mid}_upd
#define RC_DOUT {mid}_dout
#define RC_STEP {mid}_step
#define RC_STEP_QUIET {mid}_step_quiet
#define RC_GUARD {mid}_guard
#define RC_RES {mid}_res
#define RC_JAC {mid}_jac
static const double P_START[] = {_c_array([q.value for q in c.parameters])};
static const double P_MIN[] = {_c_array([q.bounds[0] for q in c.parameters])};
static const double P_MAX[] = {_c_array([q.bounds[1] for q in c.parameters])};
static const int P_TUNABLE[] = {_c_array([int(q.tunable) for q in c.parameters], "int")};
static const double U_START[] = {_c_array([i.start for i in c.inputs])};
static const double X_START[] = {_c_array([s.start for s in c.states])};
static const double X_NOMINAL[] = {_c_array([s.nominal for s in c.states])};
static const double XD_START[] = {_c_array([s.start for s in c.discrete_states])};
static const char *const REAL_NAMES[] = {{{", ".join(_c_string(n) for n in real_names) or '""'}}};
#endif
"""
    return GeneratedCode(code_c, code_h, cfg)


def _renamed(fun: ca.Function, name: str) -> ca.Function:
    """The same function under another name (code generation uses the name).

    Scalar (SX) functions are built with common subexpressions merged
    (``cse``): an expression that occurs twice, such as the whirl command at
    the two RK4 midpoint stages, is evaluated once. The operations left are
    the same, so the numbers are too.
    """
    names_in = [fun.name_in(i) for i in range(fun.n_in())]
    names_out = [fun.name_out(i) for i in range(fun.n_out())]
    if fun.is_a("SXFunction"):
        args = [ca.SX.sym(n, fun.sparsity_in(i)) for i, n in enumerate(names_in)]
        return ca.Function(name, args, fun.call(args), names_in, names_out, {"cse": True})
    args = [ca.MX.sym(n, fun.sparsity_in(i)) for i, n in enumerate(names_in)]
    return ca.Function(name, args, fun.call(args), names_in, names_out)


def _header(cg, mid, keys) -> str:
    decl = "\n".join(
        f"int {mid}_{k}(const double** arg, double** res, long long int* iw, double* w, int mem);"
        for k in keys
    )
    return f"""/* Generated by rotorcosim: declarations of the CasADi functions of '{mid}'. */
#ifndef MODEL_CASADI_H
#define MODEL_CASADI_H
{decl}
#endif
"""
