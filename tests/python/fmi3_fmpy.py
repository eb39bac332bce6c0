"""Our FMI 3.0 Co-Simulation FMUs (target/fmu/fmi3/<Model>.fmu) in FMPy.

Run by tests/tests/fmi3_fmpy.rs as `python fmi3_fmpy.py <check> <args...>`; each check
raises AssertionError with the values when it fails. The independent references are
FMPy itself (its validation, its simulate_fmu) and the FMI 2.0 FMU of the same model,
run by FMPy with the same calls: the two archives carry the same binary, so the
results must be equal bit for bit, with no tolerance.
"""
import sys
import threading

import numpy as np
import fmpy
from fmpy import read_model_description, extract
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, FMU3Model
from fmpy.validation import validate_fmu


# --- helpers ---------------------------------------------------------------------------

class Log:
    """The FMU's log messages, as FMPy's fmi3LogMessageCallback receives them."""

    def __init__(self):
        self.lines = []

    def __call__(self, env, status, category, message):
        self.lines.append((status, (category or b"").decode(), (message or b"").decode()))

    def text(self):
        return "\n".join(f"[{s}] {c}: {m}" for s, c, m in self.lines)

    def has(self, text):
        return any(text in m for _, _, m in self.lines)


def slave(fmu, name="instance", **instantiate):
    """An FMU3Slave of `fmu`, instantiated with a Log; returns (slave, log, md)."""
    md = read_model_description(fmu)
    s = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmu),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    log = Log()
    s.instantiate(logMessage=log, **instantiate)
    return s, log, md


def refused(what, call, log, message, status=3):
    """`call` fails with `status` (fmi3Error by default) and the log has `message`."""
    before = len(log.lines)
    try:
        call()
    except FMICallException as e:
        assert e.status == status, f"{what}: status {e.status}, expected {status}"
    else:
        raise AssertionError(f"{what}: accepted")
    new = "\n".join(m for _, _, m in log.lines[before:])
    assert message in new, f"{what}: the log lacks {message!r}:\n{new}"
    print(f"{what}: refused, logged {message!r}")


def real_inputs(md):
    return [v for v in md.modelVariables if v.causality == "input" and v.type == "Float64"]


def variable(md, name):
    return next(v for v in md.modelVariables if v.name == name)


def outputs(md):
    return [v for v in md.modelVariables if v.causality == "output" and v.type == "Float64"]


def input_value(v, x):
    """A value of input `v` a fraction x (0..1) from its start towards its maximum
    (30 % of the way, or 0.3 where the range is open): within its range."""
    start = float(v.start)
    top = float(v.max) if v.max is not None else start + 1.0
    return start + 0.3 * x * (top - start)


def experiment(md):
    """(start, stop, step) of the default experiment (FMPy keeps them as text)."""
    de = md.defaultExperiment
    return float(de.startTime), float(de.stopTime), float(de.stepSize)


def initialise(s, md):
    start, stop, h = experiment(md)
    s.enterInitializationMode(startTime=start, stopTime=stop)
    s.exitInitializationMode()
    return start, h


def run_steps(s, md, t, h, n, first=0):
    """n steps of h from t, the Real inputs ramped (by the step's number), the Float64
    outputs read after each; returns (rows, t)."""
    ins, outs = real_inputs(md), outputs(md)
    rows = []
    for k in range(first, first + n):
        if ins:
            s.setFloat64([v.valueReference for v in ins],
                         [input_value(v, (k % 50) / 50) for v in ins])
        event, terminate, early, last = s.doStep(t, h)
        assert not (event or terminate or early), (event, terminate, early)
        t = t + h
        assert last == t, (last, t)
        rows.append(s.getFloat64([v.valueReference for v in outs]))
    return rows, t


def same(what, a, b):
    """Bit for bit: the same column names and the same bytes."""
    assert a.dtype.names == b.dtype.names, f"{what}: columns {a.dtype.names} vs {b.dtype.names}"
    assert len(a) == len(b), f"{what}: {len(a)} rows vs {len(b)}"
    for name in a.dtype.names:
        x, y = np.asarray(a[name]), np.asarray(b[name])
        assert x.tobytes() == y.tobytes(), \
            f"{what}: column {name} differs, first at row {int(np.argmax(x != y))}: {x[x != y][:3]} vs {y[x != y][:3]}"


# --- checks ----------------------------------------------------------------------------

def check_validate(*fmus):
    """FMPy's validate_fmu finds no problem in any FMI 3.0 FMU."""
    for fmu in fmus:
        problems = validate_fmu(fmu)
        assert not problems, f"{fmu}: {problems}"
        md = read_model_description(fmu)
        assert md.fmiVersion == "3.0", md.fmiVersion
        print(f"{fmu}: FMI {md.fmiVersion}, {len(md.modelVariables)} variables, no problems found")


def check_same_results(fmu2, fmu3):
    """simulate_fmu of the FMI 3.0 FMU equals that of the FMI 2.0 one bit for bit: the
    default experiment, and one with every Real input ramped through a table."""
    same("default experiment", fmpy.simulate_fmu(fmu3), fmpy.simulate_fmu(fmu2))
    md = read_model_description(fmu3)
    ins = real_inputs(md)
    if not ins:
        print(f"{fmu3}: default experiment bit for bit; the model has no Real inputs")
        return
    start, stop, _ = experiment(md)
    times = np.linspace(start, stop, 11)
    signals = np.array([tuple([t] + [input_value(v, i / 10) for v in ins]) for i, t in enumerate(times)],
                       dtype=[("time", np.float64)] + [(v.name, np.float64) for v in ins])
    a = fmpy.simulate_fmu(fmu3, input=signals)
    b = fmpy.simulate_fmu(fmu2, input=signals)
    same("ramped inputs", a, b)
    print(f"{fmu3}: default experiment and ramped {', '.join(v.name for v in ins)} "
          f"bit for bit ({len(a)} rows, {len(a.dtype.names)} columns)")


def check_ended(crash2, crash3):
    """A run past Crash's record (stop 0.2 s, the record ends at 0.16 s). The FMU
    answers the step past the end with fmi3OK, terminateSimulation and
    lastSuccessfulTime 0.16 (as the Reference FMUs end a run); FMPy ends the run there
    without an error. With early return allowed, FMPy records the end at 0.16 and the
    result equals the FMI 2.0 one bit for bit; without, FMPy records the step's end
    time (its choice), with the values of 0.16."""
    r2 = fmpy.simulate_fmu(crash2, stop_time=0.2)
    early = fmpy.simulate_fmu(crash3, stop_time=0.2, early_return_allowed=True)
    same("ended run, early return allowed", early, r2)
    plain = fmpy.simulate_fmu(crash3, stop_time=0.2)
    h = experiment(read_model_description(crash3))[2]
    # FMI 2.0: the last row twice (FMPy samples the last successful time once more).
    assert r2["time"][-1] == r2["time"][-2] == 0.16, r2["time"][-3:]
    assert len(plain) == len(r2), (len(plain), len(r2))
    same("ended run, all rows but the last", plain[:-1], r2[:-1])
    assert plain["time"][-1] == 0.16 + h, plain["time"][-1]
    for name in r2.dtype.names[1:]:
        assert np.asarray(plain[name][-1]).tobytes() == np.asarray(r2[name][-1]).tobytes(), name
    print(f"ended run: FMPy stops at the record's end, {len(r2)} rows; with early return "
          f"bit for bit the FMI 2.0 result, without it the last row at t = {plain['time'][-1]}")

    # Call level, with no stop time (the default experiment's is the record's end).
    s, log, md = slave(crash3)
    t, _, h = experiment(md)
    s.enterInitializationMode(startTime=t)
    s.exitInitializationMode()
    # Communication points k h, as FMPy computes them; the FMU clamps the record's end
    # (0.16) into the step it falls in, so it can differ from 0.16 by the rounding of
    # k h: 1e-15 bounds that.
    start, k = t, 0
    while True:
        t = start + k * h
        event, terminate, early_return, last = s.doStep(t, h)
        if terminate:
            break
        k += 1
    assert abs(last - 0.16) <= 1e-15 and not early_return and not event, (last, early_return, event)
    assert log.has("table1.csv ends at 0.16 s"), log.text()
    x = s.getFloat64([variable(md, "x").valueReference])
    refused("a step after the end", lambda: s.doStep(t + h, h), log, "illegal call sequence")
    s.terminate()
    s.freeInstance()
    print(f"ended at call level: terminateSimulation at lastSuccessfulTime {last}, x = {x[0]}, "
          f"then fmi3DoStep refused and fmi3Terminate accepted")


def check_illegal(fmu3):
    """Calls out of sequence get fmi3Error and "illegal call sequence"; the instance
    stays usable: after fmi3Reset it runs exactly as a fresh one, then is freed."""
    s, log, md = slave(fmu3)
    outs = [v.valueReference for v in outputs(md)]
    refused("fmi3DoStep in Instantiated", lambda: s.doStep(0.0, 0.01), log, "fmi3DoStep: illegal call sequence")
    refused("fmi3ExitInitializationMode in Instantiated", s.exitInitializationMode, log, "illegal call sequence")
    refused("fmi3GetFloat64 in Instantiated", lambda: s.getFloat64(outs), log, "illegal call sequence")
    t, h = initialise(s, md)
    refused("fmi3EnterInitializationMode in Step Mode",
            lambda: s.enterInitializationMode(startTime=0.0), log, "illegal call sequence")
    refused("fmi3DoStep from the wrong time", lambda: s.doStep(t + 5 * h, h), log, "currentCommunicationPoint")
    a, _ = run_steps(s, md, t, h, 20)
    s.terminate()
    refused("fmi3DoStep in Terminated", lambda: s.doStep(t, h), log, "illegal call sequence")
    s.reset()
    t, h = initialise(s, md)
    b, _ = run_steps(s, md, t, h, 20)
    fresh, _, _ = slave(fmu3, name="fresh")
    t, h = initialise(fresh, md)
    c, _ = run_steps(fresh, md, t, h, 20)
    assert a == b == c, "after fmi3Reset the instance runs as a fresh one"
    for x in (s, fresh):
        x.terminate()
        x.freeInstance()
    print(f"{fmu3}: illegal calls refused; after reset 20 steps equal a fresh instance's")


STATES = ["instantiated", "initializationMode", "stepMode", "terminated"]


def in_state(fmu3, state, name="probe"):
    """A fresh instance in `state`, steps of the default experiment's size."""
    s, log, md = slave(fmu3, name=name)
    _, _, h = experiment(md)
    if state != "instantiated":
        s.enterInitializationMode(startTime=0.0)
    if state in ("stepMode", "terminated"):
        s.exitInitializationMode()
        run_steps(s, md, 0.0, h, 3)
    if state == "terminated":
        s.terminate()
    return s, log, md


def continuation(s, md, state):
    """From `state`, the calls that take the instance to Step Mode, then 10 steps (3
    and 10 stay within Crash's record of 20): the outputs after each."""
    _, _, h = experiment(md)
    if state == "terminated":
        s.reset()
    if state in ("instantiated", "terminated"):
        s.enterInitializationMode(startTime=0.0)
    if state != "stepMode":
        s.exitInitializationMode()
        t = 0.0
    else:
        t = 3 * h
    rows, _ = run_steps(s, md, t, h, 10, first=3 if state == "stepMode" else 0)
    return rows


def check_state_table(fmu3):
    """The FMI 3.0 Co-Simulation state table (without event mode), the kit's answer
    in each state: every call where it is not allowed is fmi3Error with "illegal call
    sequence" and changes nothing (the outputs read where they can be, and the run
    that follows, are those of an instance that never got the call); every allowed
    call is fmi3OK."""
    md = read_model_description(fmu3)
    _, _, h = experiment(md)
    out = [v.valueReference for v in outputs(md)]
    ins = real_inputs(md)
    fixed = next(v for v in md.modelVariables
                 if v.causality == "parameter" and v.variability == "fixed" and v.type == "Float64")
    calls = {
        "fmi3EnterInitializationMode": (lambda s: s.enterInitializationMode(startTime=0.0), ["instantiated"]),
        "fmi3ExitInitializationMode": (lambda s: s.exitInitializationMode(), ["initializationMode"]),
        "fmi3DoStep": (lambda s: s.doStep(3 * h, h), ["stepMode"]),
        "fmi3Terminate": (lambda s: s.terminate(), ["stepMode"]),
        "fmi3GetFloat64": (lambda s: s.getFloat64(out), ["initializationMode", "stepMode", "terminated"]),
        "fmi3SetFloat64 (fixed parameter)": (lambda s: s.setFloat64([fixed.valueReference], [float(fixed.start)]),
                                             ["instantiated", "initializationMode"]),
        "fmi3Reset": (lambda s: s.reset(), STATES),
        "fmi3SetDebugLogging": (lambda s: s.setDebugLogging(False, []), STATES),
    }
    if ins:
        calls["fmi3SetFloat64 (input)"] = (lambda s: s.setFloat64([ins[0].valueReference], [float(ins[0].start)]),
                                           ["instantiated", "initializationMode", "stepMode"])
    for state in STATES:
        untouched, _, _ = in_state(fmu3, state, "untouched")
        reference = continuation(untouched, md, state)
        for name, (call, allowed) in calls.items():
            s, log, _ = in_state(fmu3, state)
            if state in allowed:
                call(s)  # raises if not fmi3OK
            else:
                # In Step Mode the set function is allowed: the refusal is the
                # variable's (a fixed parameter, fmi2::rules), not the state machine's.
                message = ("cannot be set in Step Mode" if (name, state) == ("fmi3SetFloat64 (fixed parameter)", "stepMode")
                           else "illegal call sequence")
                before = s.getFloat64(out) if state != "instantiated" else None
                refused(f"{name} in {state}", lambda: call(s), log, message)
                after = s.getFloat64(out) if state != "instantiated" else None
                assert before == after, f"{name} in {state} changed the outputs"
                assert continuation(s, md, state) == reference, f"{name} in {state} changed the run that follows"
            s.freeInstance()
        untouched.freeInstance()
    print(f"{fmu3}: {len(calls)} calls in {len(STATES)} states as the FMI 3.0 table says; "
          f"no refused call changed an output or the run that follows")


def check_bad_arguments(fmu3):
    """Bad arguments are fmi3Error with a message naming what was wrong, and change
    nothing: an unknown value reference, a NULL array with a non-zero length, a
    value out of its range, NaN, an input of another type."""
    from ctypes import POINTER, c_double, cast
    from fmpy.fmi3 import fmi3ValueReference
    s, log, md = slave(fmu3)
    t, h = initialise(s, md)
    out = [v.valueReference for v in outputs(md)]
    last = max(v.valueReference for v in md.modelVariables)
    before = s.getFloat64(out)
    refused("an unknown value reference", lambda: s.getFloat64([last + 1]), log,
            f"unknown value reference {last + 1}")
    null = cast(None, POINTER(c_double))
    vrs = (fmi3ValueReference * 1)(out[0])
    refused("a NULL values array", lambda: s.fmi3GetFloat64(s.component, vrs, 1, null, 1), log,
            "values is NULL but its length is 1")
    refused("a NULL value reference array",
            lambda: s.fmi3GetFloat64(s.component, cast(None, POINTER(fmi3ValueReference)), 1, (c_double * 1)(), 1),
            log, "valueReferences is NULL but its length is 1")
    ins = real_inputs(md)
    if ins:
        v = ins[0]
        if v.max is not None:
            refused("an input above its maximum", lambda: s.setFloat64([v.valueReference], [float(v.max) * 2 + 1]),
                    log, v.name)
        refused("NaN for an input", lambda: s.setFloat64([v.valueReference], [float("nan")]), log, v.name)
        refused("a Float64 input set as Int32", lambda: s.setInt32([v.valueReference], [1]), log,
                f"\"{v.name}\", a Real variable: use fmi3GetFloat64/fmi3SetFloat64, not fmi3SetInt32")
    assert s.getFloat64(out) == before, "a refused call changed the outputs"
    run_steps(s, md, t, h, 5)
    s.terminate()
    s.freeInstance()
    print(f"{fmu3}: bad arguments refused, naming what was wrong; nothing changed")


def check_refused(fmu3):
    """What the FMU does not offer gets a clear status and a log line naming the
    function: event mode, clocks, configuration mode, derivatives, other types,
    Model Exchange and Scheduled Execution, an event-mode or intermediate-update
    instantiation, a wrong token, nValues other than nValueReferences, setting time."""
    s, log, md = slave(fmu3)
    t, h = initialise(s, md)
    out = outputs(md)[0]
    time = variable(md, "time")
    refused("fmi3EnterEventMode", s.enterEventMode, log, "fmi3EnterEventMode: not supported: event mode")
    refused("fmi3EnterStepMode", s.enterStepMode, log, "fmi3EnterStepMode: not supported: event mode")
    refused("fmi3UpdateDiscreteStates", s.updateDiscreteStates, log, "fmi3UpdateDiscreteStates: not supported")
    refused("fmi3EnterConfigurationMode", lambda: s.fmi3EnterConfigurationMode(s.component), log,
            "fmi3EnterConfigurationMode: not supported: configuration mode")
    refused("fmi3GetClock", lambda: s.getClock([out.valueReference]), log,
            f"value reference {out.valueReference} is \"{out.name}\", a Real variable: use fmi3GetFloat64/fmi3SetFloat64, not fmi3GetClock")
    from ctypes import c_double, c_int
    from fmpy.fmi3 import fmi3ValueReference
    vrs = (fmi3ValueReference * 1)(out.valueReference)
    refused("fmi3GetIntervalDecimal",
            lambda: s.fmi3GetIntervalDecimal(s.component, vrs, 1, (c_double * 1)(), (c_int * 1)()), log,
            "fmi3GetIntervalDecimal: not supported: clocks")
    refused("fmi3GetFloat32", lambda: s.getFloat32([out.valueReference]), log,
            f"value reference {out.valueReference} is \"{out.name}\", a Real variable: use fmi3GetFloat64/fmi3SetFloat64, not fmi3GetFloat32")
    refused("fmi3GetUInt64", lambda: s.getUInt64([out.valueReference]), log, "not fmi3GetUInt64")
    refused("fmi3GetFloat64 with nValues 2 for one value reference",
            lambda: s.getFloat64([out.valueReference], nValues=2), log,
            "nValues = 2, but nValueReferences = 1")
    refused("fmi3GetDirectionalDerivative",
            lambda: s.getDirectionalDerivative([out.valueReference], [out.valueReference], [1.0]), log,
            "fmi3GetDirectionalDerivative: not supported: directional derivatives")
    refused("fmi3GetOutputDerivatives", lambda: s.getOutputDerivatives([out.valueReference], [1]), log,
            "fmi3GetOutputDerivatives: not supported: output derivatives")
    refused("fmi3SetFloat64 of time", lambda: s.setFloat64([time.valueReference], [1.0]), log,
            "the independent variable")
    refused("fmi3GetInt32 of time", lambda: s.getInt32([time.valueReference]), log,
            "\"time\", a Real variable: use fmi3GetFloat64/fmi3SetFloat64, not fmi3GetInt32")
    # time is readable, and is the FMU's time.
    run_steps(s, md, t, h, 3)
    assert s.getFloat64([time.valueReference])[0] == t + 3 * h, s.getFloat64([time.valueReference])
    # Still usable after all this.
    run_steps(s, md, t + 3 * h, h, 3, first=3)
    s.terminate()
    s.freeInstance()

    def instantiation_refused(what, make, message):
        log = Log()
        try:
            make(log)
        except Exception as e:  # FMPy: "Failed to instantiate FMU"
            assert "Failed to instantiate" in str(e), str(e)
        else:
            raise AssertionError(f"{what}: instantiated")
        assert log.has(message), f"{what}: the log lacks {message!r}:\n{log.text()}"
        print(f"{what}: NULL, logged {message!r}")

    d = extract(fmu3)
    ident = md.coSimulation.modelIdentifier

    def cs(**kw):
        token = kw.pop("guid", md.guid)
        return lambda log: FMU3Slave(guid=token, unzipDirectory=d, modelIdentifier=ident,
                                     instanceName="x").instantiate(logMessage=log, **kw)

    instantiation_refused("fmi3InstantiateModelExchange",
                          lambda log: FMU3Model(guid=md.guid, unzipDirectory=d, modelIdentifier=ident,
                                                instanceName="x").instantiate(logMessage=log),
                          "fmi3InstantiateModelExchange: " + ident + " is a Co-Simulation FMU; Model Exchange is not supported")
    instantiation_refused("eventModeUsed", cs(eventModeUsed=True),
                          "eventModeUsed is true, but event mode is not supported")
    instantiation_refused("required intermediate variables", cs(requiredIntermediateVariables=[out.valueReference]),
                          "intermediate update is not supported")
    instantiation_refused("a wrong instantiation token", cs(guid="{00000000-0000-0000-0000-000000000000}"),
                          "instantiationToken mismatch")
    print(f"{fmu3}: every refusal has fmi3Error (or NULL) and a log line naming the function")


def check_state(fmu3):
    """FMU states: fmi3GetFMUState, then fmi3SetFMUState, and the serialized state
    deserialized into this instance and into a second one: each continues exactly as
    the first run from the saved point did (the same inputs set at each step)."""
    s, log, md = slave(fmu3)
    t, h = initialise(s, md)
    _, t = run_steps(s, md, t, h, 25)
    saved = s.getFMUState()
    a, _ = run_steps(s, md, t, h, 40, first=25)
    s.setFMUState(saved)
    b, _ = run_steps(s, md, t, h, 40, first=25)
    data = s.serializeFMUState(saved)
    again = s.deserializeFMUState(data)
    s.setFMUState(again)
    c, _ = run_steps(s, md, t, h, 40, first=25)
    other, _, _ = slave(fmu3, name="other")
    elsewhere = other.deserializeFMUState(data)
    other.setFMUState(elsewhere)
    d, _ = run_steps(other, md, t, h, 40, first=25)
    assert a == b, "fmi3SetFMUState continues as the first run did"
    assert a == c, "the deserialized state continues as the first run did"
    assert a == d, "the deserialized state continues in a second instance as in the first"
    for x, states in ((s, (saved, again)), (other, (elsewhere,))):
        for st in states:
            x.freeFMUState(st)
        x.terminate()
        x.freeInstance()
    print(f"{fmu3}: state round trips (get/set, serialize/deserialize into this and another "
          f"instance, {len(data)} bytes) continue bit for bit over 40 steps")


def check_threads(fmu3, parameter):
    """Two instances with different values of `parameter`, stepped at once in two
    threads (ctypes releases the GIL in the calls), give what each gives alone."""
    md = read_model_description(fmu3)
    p = variable(md, parameter)
    values = [float(p.start), (float(p.start) + float(p.max)) / 2]

    def run(value, name, out, barrier=None):
        s, log, _ = slave(fmu3, name=name)
        s.setFloat64([p.valueReference], [value])
        t, h = initialise(s, md)
        if barrier:
            barrier.wait()
        out[name], _ = run_steps(s, md, t, h, 300)
        s.terminate()
        s.freeInstance()

    alone = {}
    for i, v in enumerate(values):
        run(v, f"alone{i}", alone)
    together = {}
    barrier = threading.Barrier(2)
    threads = [threading.Thread(target=run, args=(v, f"thread{i}", together, barrier)) for i, v in enumerate(values)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert together["thread0"] == alone["alone0"] and together["thread1"] == alone["alone1"], \
        "each thread's instance gives what it gives alone"
    assert alone["alone0"] != alone["alone1"], f"{parameter} changes the outputs"
    print(f"{fmu3}: two instances ({parameter} = {values}) in two threads, 300 steps each, "
          f"equal the instances run alone")


if __name__ == "__main__":
    check, *args = sys.argv[1:]
    globals()["check_" + check](*args)
