"""Run one cylinder case through FMPy's FMU2Slave and write the chassis angle at every
communication point, so `cargo xtask conformance` can compare it with the same case run through
the C API from Rust.

Usage: python fmpy_case1.py FMU OUT.f64 STEP STOP T_ON T_OFF [name=value ...]

Communication points are t_k = k * STEP (not accumulated), the Boolean input `actuate` is true
for T_ON <= t_k < T_OFF, set before each fmi2DoStep; `name=value` pairs are start values set in
Instantiated (Integer variables take integers). OUT.f64 gets theta(t_0..t_n) as little-endian
float64. Any FMU log message of status Warning or worse, or any non-OK return, fails the run.
"""
import sys
import warnings
from ctypes import byref

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2OK
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, calloc, free
from fmpy.logging import addLoggerProxy

warnings.simplefilter("error")  # a Python warning from FMPy is a failure too
problems = []


def on_log(env, instance, status, category, message):
    text = message.decode(errors="replace") if message else ""
    if status != fmi2OK:
        problems.append(f"FMU logged status {status} [{category}]: {text}")


def main(fmu, out, step, stop, t_on, t_off, pairs):
    md = read_model_description(fmu, validate=True)
    unzipdir = extract(fmu)
    vars_by_name = {v.name: v for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy_case1")
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(on_log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))
    slave.instantiate(callbacks=callbacks)
    slave.setupExperiment(startTime=0.0, stopTime=stop)
    for pair in pairs:
        name, value = pair.split("=", 1)
        v = vars_by_name[name]
        if v.type == "Real":
            slave.setReal([v.valueReference], [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            slave.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            slave.setBoolean([v.valueReference], [value == "true"])
        else:
            raise ValueError(f"unsupported type of {name}")
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    theta = vars_by_name["theta"].valueReference
    actuate = vars_by_name["actuate"].valueReference
    n = int(round(stop / step))
    values = [slave.getReal([theta])[0]]
    for k in range(n):
        t = k * step
        slave.setBoolean([actuate], [t_on <= t < t_off])
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        values.append(slave.getReal([theta])[0])
    slave.terminate()
    slave.freeInstance()
    np.array(values, dtype="<f8").tofile(out)
    for p in problems:
        print(p)
    print(f"{n} steps, theta({stop}) = {values[-1]!r}")
    return 1 if problems else 0


if __name__ == "__main__":
    a = sys.argv
    sys.exit(main(a[1], a[2], float(a[3]), float(a[4]), float(a[5]), float(a[6]), a[7:]))
