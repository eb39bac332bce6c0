"""FMPy's side of the step_overhead bench (runner/benches/step_overhead.rs).

    python fmpy_step.py FMU STEP RUNS OUTPUT[,OUTPUT...]

Runs the FMU's default experiment (start and stop time, default parameters) RUNS
times with the communication step STEP, as a plain FMPy loop: per step
`fmu.doStep(t, h)` and `fmu.getReal(vrs)` of the named outputs, on an
`fmpy.fmi2.FMU2Slave`. Only the stepping loop is timed (time.perf_counter_ns);
extracting, instantiating and initialising are not. Prints one JSON object:
{"ns": total ns of the loops, "steps": total steps, "last": the outputs after the
last step of the last run}.
"""

import json
import shutil
import sys
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def main():
    path, step, runs, names = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    md = read_model_description(path)
    by_name = {v.name: v.valueReference for v in md.modelVariables}
    vrs = [by_name[n] for n in names.split(",")]
    de = md.defaultExperiment
    # FMPy keeps the DefaultExperiment attributes as strings.
    start = float(de.startTime) if de and de.startTime is not None else 0.0
    stop = float(de.stopTime) if de and de.stopTime is not None else start + 1.0
    n = round((stop - start) / step)
    unzipdir = extract(path)
    total_ns = 0
    last = []
    try:
        for _ in range(runs):
            fmu = FMU2Slave(
                guid=md.guid,
                unzipDirectory=unzipdir,
                modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName="bench",
            )
            fmu.instantiate()
            fmu.setupExperiment(startTime=start, stopTime=stop)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            h = step
            t0 = time.perf_counter_ns()
            for i in range(n):
                fmu.doStep(start + i * h, h)
                values = fmu.getReal(vrs)
            total_ns += time.perf_counter_ns() - t0
            last = values
            fmu.terminate()
            fmu.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    print(json.dumps({"ns": total_ns, "steps": runs * n, "last": last}))


if __name__ == "__main__":
    main()
