"""Misuse an FMU through its C API; print one JSON line per case.

Run in a subprocess by tests/fmus/test_fmu_bad_input.py so that a crash fails the test
instead of killing the test session. Usage: python bad_calls.py FMU
"""

import ctypes
import json
import math
import sys

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

messages = []


def logger(env, name, status, category, message):
    messages.append((status, message.decode(errors="replace")))


cb = fmi2CallbackFunctions()
cb.logger = fmi2CallbackLoggerTYPE(logger)

path = sys.argv[1]
md = read_model_description(path)
unzip = extract(path)
vr = {v.name: v.valueReference for v in md.modelVariables}
inputs = [v for v in md.modelVariables if v.causality == "input"]


def new():
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="probe")
    fmu.instantiate(callbacks=cb)
    return fmu


def initialized():
    fmu = new()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu


def case(name, call):
    del messages[:]
    try:
        call()
        status = 0
    except FMICallException as exc:
        status = exc.status
    print(json.dumps({"case": name, "status": status,
                      "messages": [m for _, m in messages]}), flush=True)


fmu = initialized()
case("nan_input", lambda: fmu.setReal([inputs[0].valueReference], [math.nan]))
case("inf_input", lambda: fmu.setReal([inputs[0].valueReference], [math.inf]))
case("unknown_vr_get", lambda: fmu.getReal([99999]))
case("unknown_vr_set", lambda: fmu.setReal([99999], [1.0]))
case("zero_step", lambda: fmu.doStep(0.0, 0.0))
case("negative_step", lambda: fmu.doStep(0.0, -1e-3))
case("wrong_time", lambda: fmu.doStep(1.0, 1e-3))
case("set_output", lambda: fmu.setReal([vr[md.outputs[0].variable.name]], [1.0]))
case("good_step_after_errors", lambda: fmu.doStep(0.0, 1e-4))
case("null_pointer", lambda: fmu.fmi2GetReal(fmu.component, None, 1, None))

fmu2 = new()
case("dostep_before_init", lambda: fmu2.doStep(0.0, 1e-4))
case("exit_init_before_enter", lambda: fmu2.exitInitializationMode())

# a step that fails puts the FMU in the error state; doStep after error is refused
fmu3 = initialized()
case("huge_step", lambda: fmu3.doStep(0.0, 1e6))
case("dostep_after_error", lambda: fmu3.doStep(1e6, 1e-4))
case("reset_after_error", lambda: fmu3.reset())

# freeing twice: raw C call (fmpy's freeInstance would also unload the library)
fmu4 = new()
fmu4.fmi2FreeInstance(fmu4.component)
del messages[:]
fmu4.fmi2FreeInstance(fmu4.component)
print(json.dumps({"case": "free_twice", "status": 0, "messages": [m for _, m in messages]}),
      flush=True)
case("dostep_after_free", lambda: fmu4.doStep(0.0, 1e-4))
print(json.dumps({"case": "done"}), flush=True)
