"""Checks of Driveline.fmu through FMPy (PyPI), against closed forms and the runner.

Run by tests/tests/driveline_fmpy.rs as `python driveline_fmpy.py <check> <args...>`;
each check raises AssertionError with the numbers when it fails. The expected values
are computed here from the paper's tractive balance (MODELS.md section 2) and the
FMU's own start values, independently of the Rust code.
"""
import csv
import json
import math
import sys

import numpy as np
import fmpy
from fmu_checks import assert_refused
from fmpy.fmi2 import FMU2Slave

G = 9.80665


def close(actual, expected, rel, what):
    assert abs(actual - expected) <= rel * abs(expected), \
        f"{what}: got {actual!r}, expected {expected!r} (relative tolerance {rel})"


def starts(md):
    """Start values of the model description, by name (Booleans as 0/1)."""
    out = {}
    for v in md.modelVariables:
        if v.start is not None:
            text = str(v.start)
            out[v.name] = {"true": 1.0, "false": 0.0}[text] if text in ("true", "false") else float(text)
    return out


def check_defaults(fmu):
    """The default experiment: a flying start at v_0 in the gear input's gear with the
    constant input torque, clutch locked. m delta dv/dt = A0 - B v^2 with
    F_o = T i_m i_0 eta / r_d, A0 = F_o - f_0 m g, B = rho C_d A / 2 and
    m delta = m + (4 J_w + eta J_e (i_m i_0)^2) / r_d^2: v(t) is a tanh."""
    md = fmpy.read_model_description(fmu)
    p = starts(md)
    r = fmpy.simulate_fmu(fmu, output=["v", "s", "a", "gear_engaged", "engine_speed", "delta"])
    de = md.defaultExperiment
    assert r["time"][0] == float(de.startTime)
    close(r["time"][-1], float(de.stopTime), 1e-12, "default experiment stop")
    k = int(p["gear"])
    g = p[f"i_{k}"] * p["i_0"]
    m, rd = p["m"], p["r_d"]
    m_delta = m + (4 * p["J_w"] + p["eta"] * p["J_e"] * g * g) / rd**2
    a0 = p["engine_torque"] * g * p["eta"] / rd - p["f_0"] * m * G
    b = 0.5 * p["rho"] * p["C_d"] * p["A"]
    v_inf = math.sqrt(a0 / b)
    rate = math.sqrt(a0 * b) / m_delta
    tau0 = math.atanh(p["v_0"] / v_inf)
    v = v_inf * np.tanh(r["time"] * rate + tau0)
    # RK4 at 1 ms inside the FMU on a 30 s time constant: rounding-level errors; 1e-10.
    err = np.max(np.abs(r["v"] - v) / v)
    assert err <= 1e-10, f"v(t) differs from the tanh by {err} (relative)"
    assert np.all(r["gear_engaged"] == k), "the default run stays in its gear"
    close(r["delta"][0], m_delta / m, 1e-14, "delta output")
    close(r["engine_speed"][-1], g * r["v"][-1] / rd, 1e-14, "engine speed = i_m i_0 v / r_d")
    print(f"default run: {3.6 * r['v'][0]:.1f} -> {3.6 * r['v'][-1]:.2f} km/h in gear {k} "
          f"(tanh closed form to {err:.1e}); delta = {r['delta'][0]:.4f}")


def check_rejects(fmu):
    """Bad parameters and inputs fail at the call that sets them or at initialisation,
    with the FMU's message naming the variable."""
    cases = [({"m": 0.0}, "m = 0 is out of range"),
             ({"eta": 0.0}, "eta = 0 is out of range: allowed (0, 1]"),
             ({"eta": 1.2}, "eta = 1.2 is out of range"),
             ({"r_d": 0.0}, "r_d = 0 is out of range"),
             ({"phi": 0.0}, "phi = 0 is out of range"),
             ({"gear": 6}, "gear = 6 is out of range"),
             ({"i_5": 0.0, "gear": 5}, "gear = 5 selects i_5 = 0"),
             ({"i_cvt_min": 2.0, "i_cvt_max": 1.0, "shift_law": 4},
              "the CVT range is empty: i_cvt_min = 2 must be below i_cvt_max = 1"),
             ({"i_3": 0.0}, "i_4 = 1.156 but i_3 = 0"),
             ({"gear": 1}, "in gear 1 turns the engine at 12917 rpm, above n_e_max = 6500 rpm"),
             ({"n_e0": 7000.0}, "n_e0 = 7000 rpm is above n_e_max = 6500 rpm"),
             ({"shift_law": 5}, "shift_law = 5 is out of range")]
    assert_refused(fmu, cases, stop_time=0.1)


def check_master(engine_fmu, driveline_fmu, system_json, runner_csv):
    """Engine + Driveline stepped by a small Gauss-Seidel master over two FMU2Slaves,
    as the runner does it for the system file: start values, inputs propagated at
    initialisation in feedthrough order (the Driveline's inputs first, then the
    Engine's speed), then per step: Driveline (torque of the last communication point),
    then Engine (the new speed). Compared with the runner's result row by row."""
    system = json.load(open(system_json))
    inst = {i["name"]: i for i in system["instances"]}
    fmus = {"engine": engine_fmu, "driveline": driveline_fmu}
    conns = [tuple(x.strip() for x in c.split("->")) for c in system["connections"]]
    t0, stop, h = system.get("start", 0.0), system["stop"], system["step"]
    # The launch input: linear interpolation of the CSV's columns (Real inputs).
    inputs = {}
    if "input" in system:
        with open(system["input"]) as f:
            rows = list(csv.reader(f))
        names = [n.strip().strip('"') for n in rows[0]]
        data = np.array([[float(x) for x in r] for r in rows[1:]])
        for j, n in enumerate(names[1:], start=1):
            inputs[n] = (data[:, 0], data[:, j])

    slaves, vrs = {}, {}
    for name, path in fmus.items():
        md = fmpy.read_model_description(path)
        unzipped = fmpy.extract(path)
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        s.instantiate()
        s.setupExperiment(startTime=t0, stopTime=stop)
        vrs[name] = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
        slaves[name] = s

    def setv(inst_name, var, x):
        vr, ty = vrs[inst_name][var]
        s = slaves[inst_name]
        if ty == "Real":
            s.setReal([vr], [float(x)])
        elif ty == "Integer":
            s.setInteger([vr], [int(round(x))])
        else:
            s.setBoolean([vr], [bool(x)])

    def getv(inst_name, var):
        vr, ty = vrs[inst_name][var]
        s = slaves[inst_name]
        if ty == "Real":
            return s.getReal([vr])[0]
        if ty == "Integer":
            return float(s.getInteger([vr])[0])
        return float(s.getBoolean([vr])[0])

    # Start values in initialization mode, where parameters and inputs may all be set.
    for name in fmus:
        slaves[name].enterInitializationMode()
        for var, x in inst[name].get("start", {}).items():
            setv(name, var, float(x))

    def feed(dst, t):
        for src, d in conns:
            di, dv = d.split(".", 1)
            if di == dst:
                si, sv = src.split(".", 1)
                setv(di, dv, getv(si, sv))
        for full, (tt, yy) in inputs.items():
            di, dv = full.split(".", 1)
            if di == dst:
                setv(di, dv, np.interp(t, tt, yy))

    order = ["driveline", "engine"]
    for name in order:
        feed(name, t0)
    for name in fmus:
        slaves[name].exitInitializationMode()

    record = system["record"]

    def row():
        return [getv(*c.split(".", 1)) for c in record]

    ours = [[t0] + row()]
    n = int(round((stop - t0) / h))
    for k in range(n):
        t = t0 + k * h
        for name in order:
            feed(name, t)
            slaves[name].doStep(currentCommunicationPoint=t, communicationStepSize=h)
        ours.append([t0 + (k + 1) * h] + row())
    for s in slaves.values():
        s.terminate()
        s.freeInstance()

    with open(runner_csv) as f:
        rows = list(csv.reader(f))
    header = [c.strip().strip('"') for c in rows[0]]
    theirs = np.array([[float(x) for x in r] for r in rows[1:]])
    ours = np.array(ours)
    assert header == ["time"] + record, f"columns {header} vs {record}"
    assert ours.shape == theirs.shape, f"{ours.shape} rows here, {theirs.shape} from the runner"
    worst = 0.0
    for j, name in enumerate(header):
        scale = max(1.0, np.max(np.abs(theirs[:, j])))
        err = np.max(np.abs(ours[:, j] - theirs[:, j])) / scale
        # Both masters call the same binaries in the same order with the same values;
        # only the input interpolation may differ by an ulp: 1e-9 of each column's scale.
        assert err <= 1e-9, f"{name}: FMPy master and runner differ by {err} (of {scale})"
        worst = max(worst, err)
    print(f"FMPy master agrees with the runner on {len(header) - 1} columns x {len(ours)} rows "
          f"to {worst:.1e}; v(end) = {3.6 * ours[-1, header.index('driveline.v')]:.3f} km/h")


if __name__ == "__main__":
    globals()["check_" + sys.argv[1]](*sys.argv[2:])
