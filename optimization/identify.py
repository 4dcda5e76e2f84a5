"""Controllers without equations enter the optimization by identification from their FMU.

A controller that is an FMU made elsewhere (a user's PID from another tool) has
no CasADi equations. What the synchronous analyses need of it is its frequency
response ``G(omega)``: the current demand per metre of rotor displacement at
the frequencies of the rub (Omega and its neighbourhood for the slope). It is
measured by co-simulating the FMU alone (FMPy, the scenario's communication
step) with a circular input orbit ``x + i y = a exp(i omega t)`` (held over each
step at the value the master would give it where the FMU reads it: the step's
end for an FMU that interpolates its inputs, the start otherwise) and fitting
``d(t) = c_0 + c_+ exp(i omega t) + c_- exp(-i omega t)`` to the demand
``d = i_x + i i_y`` over whole periods after a settling time; ``G = -c_+ / a``.
``c_0`` absorbs the integrator's offset; the relative residual of the fit and
``|c_-| / |c_+|`` (anisotropy, nonlinearity) are reported and must stay below
``tolerance``. The response includes the controller's own sample-and-hold as
the FMU delivers it, so the actuator model adds only its amplifier.

The FMU's connections in the scenario give the ports and their factors (an FMU
declaring no units is connected with explicit factors).

Example
-------
>>> from rotorcosim.optimization.roles import scenario_roles
>>> ident = identify_scenario_controller(scenario_roles("fig9_split_blackbox.toml"),
...                                      speed=1000.0, gap=8e-4)    # doctest: +SKIP
>>> round(abs(ident.at(1000.0)))                                 # doctest: +SKIP
16608
"""

from __future__ import annotations

import contextlib
import io
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ..models.component import ComponentError

__all__ = ["IdentificationError", "IdentifiedController", "frequency_response",
           "identify_scenario_controller"]


class IdentificationError(ComponentError):
    """A component could not be identified from its FMU."""


@dataclass(frozen=True)
class IdentifiedController:
    """Frequency response of a controller measured from its FMU.

    Attributes
    ----------
    name:
        Component name.
    method:
        ``"frequency-response"`` (co-simulation of the FMU alone).
    frequencies, response:
        ``omega`` (rad/s) and ``G(omega)`` (A/m, complex): current demand per
        metre of displacement, ``d = -G w``.
    fit_residual, counter_rotating:
        Largest relative residual of the harmonic fit and largest ``|c_-| / |c_+|``.
    wall_time_s:
        Time spent co-simulating the FMU.
    """

    name: str
    method: str
    frequencies: np.ndarray
    response: np.ndarray
    fit_residual: float
    counter_rotating: float
    wall_time_s: float

    def at(self, omega: float) -> complex:
        """``G(omega)``: the measured value, or the quadratic through the measured points."""
        w = self.frequencies
        lo, hi = float(np.min(w)), float(np.max(w))
        if not lo - 1e-9 * hi <= omega <= hi * (1 + 1e-9):
            raise IdentificationError(f"{self.name}: G({omega} rad/s) requested outside the "
                                      f"identified range [{lo}, {hi}] rad/s")
        k = np.argmin(np.abs(w - omega))
        if abs(w[k] - omega) <= 1e-12 * hi or w.size < 3:
            return complex(self.response[k])
        c = np.polyfit(w - omega, self.response, min(2, w.size - 1))
        return complex(c[-1])

    def as_dict(self) -> dict[str, Any]:
        return {"component": self.name, "method": self.method,
                "frequencies_rad_s": [float(x) for x in self.frequencies],
                "response_re": [float(g.real) for g in self.response],
                "response_im": [float(g.imag) for g in self.response],
                "fit_residual": self.fit_residual, "counter_rotating": self.counter_rotating,
                "wall_time_s": self.wall_time_s}


def frequency_response(fmu: str | Path, *, inputs: tuple[str, str], outputs: tuple[str, str],
                       omegas, amplitude: float, step: float,
                       input_factors=(1.0, 1.0), output_factors=(1.0, 1.0),
                       start_values: Mapping[str, float] | None = None,
                       settle_periods: float = 3.0, periods: int = 4,
                       name: str = "controller") -> tuple[np.ndarray, float, float]:
    """Measure ``G(omega)`` of a two-axis controller FMU by co-simulating it alone.

    Returns
    -------
    (G, fit_residual, counter_rotating):
        ``G`` complex per ``omega``; the worst relative fit residual and ``|c_-|/|c_+|``.
    """
    from fmpy import read_model_description, simulate_fmu

    # FMPy holds each input over the step at its value at the step's start. The master
    # feeds an FMU that can interpolate inputs their extrapolation, so at the end of the
    # step (where a sampled controller reads them) it sees the orbit's value there: the
    # probe then holds that value. Other FMUs get held inputs from the master as well.
    try:
        cs = read_model_description(str(fmu)).coSimulation
    except Exception as exc:  # noqa: BLE001 -- a foreign file: report what it is
        raise IdentificationError(f"{name}: cannot read the FMU {fmu}: {exc}") from None
    if cs is None:
        raise IdentificationError(f"{name}: {fmu} is not a co-simulation FMU")
    lead = 1.0 if cs.canInterpolateInputs else 0.0
    out = []
    worst_res, worst_cr = 0.0, 0.0
    for omega in np.asarray(omegas, float):
        T = 2.0 * math.pi / omega
        n_fit = int(round(periods * T / step))  # whole periods to within half a step
        t_end = (math.ceil(settle_periods * T / step) + n_fit) * step
        t = np.arange(0.0, t_end + 0.5 * step, step)
        sig = np.zeros(t.size, dtype=[("time", float), (inputs[0], float), (inputs[1], float)])
        sig["time"] = t
        tm = t + lead * step
        sig[inputs[0]] = input_factors[0] * amplitude * np.cos(omega * tm)
        sig[inputs[1]] = input_factors[1] * amplitude * np.sin(omega * tm)
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # FMPy's notes on unset inputs
                    res = simulate_fmu(str(fmu), stop_time=float(t[-1]), step_size=step,
                                   output_interval=step, input=sig, output=list(outputs),
                                   start_values=dict(start_values or {}),
                                   fmi_type="CoSimulation")
        except Exception as exc:  # noqa: BLE001 -- any failure of a foreign FMU is reported
            raise IdentificationError(
                f"{name}: the frequency-response probe failed at {omega:.6g} rad/s: "
                f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
            ) from None
        tt = np.asarray(res["time"], float)[-n_fit:]
        d = (output_factors[0] * np.asarray(res[outputs[0]], float)[-n_fit:]
             + 1j * output_factors[1] * np.asarray(res[outputs[1]], float)[-n_fit:])
        A = np.column_stack([np.ones_like(tt), np.exp(1j * omega * tt), np.exp(-1j * omega * tt)])
        c, *_ = np.linalg.lstsq(A, d, rcond=None)
        if not np.all(np.isfinite(c)) or abs(c[1]) == 0.0:
            raise IdentificationError(f"{name}: the frequency-response probe at {omega:.6g} "
                                      f"rad/s gave no response on {outputs}")
        fit = np.linalg.norm(A @ c - d) / max(np.linalg.norm(d - c[0]), 1e-300)
        worst_res = max(worst_res, float(fit))
        worst_cr = max(worst_cr, float(abs(c[2]) / abs(c[1])))
        out.append(-complex(c[1]) / amplitude)
    return np.array(out), worst_res, worst_cr


def identify_scenario_controller(roles, *, speed: float, gap: float, spread: float = 0.02,
                                 amplitude: float | None = None, tolerance: float = 0.05,
                                 progress: Callable[[str], None] | None = None
                                 ) -> IdentifiedController:
    """Identify the scenario's controller (role ``controller``) around ``speed``.

    Parameters
    ----------
    roles:
        :class:`~.roles.ScenarioRoles` with ``controller_source == "identified"``.
    speed:
        Omega (rad/s); the response is measured at ``Omega (1 - spread)``, Omega,
        ``Omega (1 + spread)``.
    gap:
        The AMB's radial gap (m).
    amplitude:
        Orbit radius of the probe (m); default 2 % of ``gap`` (linear range).
    tolerance:
        Largest accepted fit residual and counter-rotating ratio.
    """
    scn = roles.scenario
    comp, ports = roles.controller, roles.ports
    spec = scn.components[comp]
    if spec.builtin is not None:
        from ..cosim.system import resolve_builtin_fmu
        from ..models.registry import split_build_options

        build, model = split_build_options(spec.build)
        path = resolve_builtin_fmu(spec.builtin, **{**build, **model})
    else:
        path = _fmu_path(scn, comp)
    a = amplitude if amplitude is not None else 0.02 * gap
    omegas = np.array([speed * (1.0 - spread), speed, speed * (1.0 + spread)])
    if progress:
        progress(f"identify {comp}: frequency response of {Path(path).name} at "
                 f"{', '.join(f'{w:.0f}' for w in omegas)} rad/s")
    t0 = time.perf_counter()
    G, res, cr = frequency_response(path, inputs=ports.inputs, outputs=ports.outputs,
                                    omegas=omegas, amplitude=a, step=scn.experiment.step,
                                    input_factors=ports.input_factors,
                                    output_factors=ports.output_factors,
                                    start_values={k: float(v) for k, v in
                                                  spec.parameters.items()}, name=comp)
    if res > tolerance or cr > tolerance:
        raise IdentificationError(
            f"{comp}: not identifiable as a linear isotropic controller: harmonic fit residual "
            f"{res:.3g}, counter-rotating ratio {cr:.3g}; expected both <= {tolerance}")
    return IdentifiedController(comp, "frequency-response", omegas, G, res, cr,
                                time.perf_counter() - t0)


def _fmu_path(scn, comp: str) -> Path:
    """The FMU file of component ``comp`` (relative paths against the scenario's folder)."""
    p = Path(scn.components[comp].fmu)
    if not p.is_absolute() and scn.base_dir is not None:
        p = Path(scn.base_dir) / p
    if not p.is_file():
        raise IdentificationError(f"{scn.origin}: components.{comp}.fmu: no FMU file at {p}")
    return p
