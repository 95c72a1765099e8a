#!/usr/bin/env python3
"""The fmpy baseline of the dipc bench: drive DipcPlant and FlqgController with fmpy's FMU2Slave
from a plain Python loop, Gauss-Seidel order as the dipc master (plant steps with the held command,
then the controller gets the new noisy positions), and print the wall time of the step loop as JSON.

Called by `cargo run --release -p dipc-bench`; not a pytest test. The loop does not log: it is the
cheapest fmpy co-simulation of this closed loop, so the ratio to the runner (which logs every
output to MCAP) is conservative. The noise samples are drawn before the timed loop.

Usage: fmpy_loop.py --plant DipcPlant.fmu --ctrl FlqgController.fmu [--stop 10] [--step 0.001]
                    [--trials 3] [--law 2] [--estimator 4] [--std 1e-3]
"""

import json
import math
import platform
import random
import shutil
import sys
import time

from peer_args import loop_arguments


def vrs(md, names):
    by_name = {v.name: v.valueReference for v in md.modelVariables}
    missing = [n for n in names if n not in by_name]
    if missing:
        raise SystemExit(f"{md.modelName}: no variable(s) {missing}")
    return [by_name[n] for n in names]


def instance(FMU2Slave, md, unzipdir, name):
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    fmu.instantiate()
    return fmu


def trial(args, FMU2Slave, pmd, pdir, cmd, cdir, noise):
    n = int(round(args.stop / args.step))
    h = args.step
    plant = instance(FMU2Slave, pmd, pdir, "plant")
    ctrl = instance(FMU2Slave, cmd, cdir, "ctrl")
    p_start = vrs(pmd, ["theta1_start", "theta2_start"])
    p_u = vrs(pmd, ["u"])
    p_y = vrs(pmd, ["theta0", "theta1", "theta2"])
    c_y = vrs(cmd, ["y_theta0", "y_theta1", "y_theta2"])
    c_u = vrs(cmd, ["u"])
    plant.setReal(p_start, [math.pi / 6, math.pi / 6])
    ctrl.setReal(vrs(cmd, ["Ts"]), [h])
    ctrl.setInteger(vrs(cmd, ["law", "estimator"]), [args.law, args.estimator])
    for f in (plant, ctrl):
        f.setupExperiment(startTime=0.0, stopTime=args.stop)
        f.enterInitializationMode()
    y = plant.getReal(p_y)
    w0, w1, w2 = noise
    ctrl.setReal(c_y, [y[0] + w0[0], y[1] + w1[0], y[2] + w2[0]])
    for f in (plant, ctrl):
        f.exitInitializationMode()
    u = ctrl.getReal(c_u)[0]

    # Timed: the step loop only (instantiation and initialization excluded).
    t0 = time.perf_counter()
    for k in range(n):
        t = k * h
        plant.setReal(p_u, [u])
        plant.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        y = plant.getReal(p_y)
        j = k + 1
        ctrl.setReal(c_y, [y[0] + w0[j], y[1] + w1[j], y[2] + w2[j]])
        ctrl.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        u = ctrl.getReal(c_u)[0]
    wall = time.perf_counter() - t0

    final = plant.getReal(p_y)
    for f in (plant, ctrl):
        f.terminate()
        f.freeInstance()
    return {"wall_s": wall, "steps": n, "final_theta": list(final), "final_u": u}


def main():
    ap = loop_arguments(__doc__)
    ap.add_argument("--std", type=float, default=1e-3)
    args = ap.parse_args()

    try:
        import fmpy
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
    except ImportError as e:
        print(json.dumps({"skipped": f"fmpy is not importable: {e}"}))
        return 0

    pmd = read_model_description(args.plant)
    cmd = read_model_description(args.ctrl)
    n = int(round(args.stop / args.step))
    rng = random.Random(1)
    noise = [[rng.gauss(0.0, args.std) for _ in range(n + 1)] for _ in range(3)]
    # extract() unzips into fresh temporary directories; remove them however the trials end.
    dirs = []
    try:
        pdir = extract(args.plant)
        dirs.append(pdir)
        cdir = extract(args.ctrl)
        dirs.append(cdir)
        trials = [trial(args, FMU2Slave, pmd, pdir, cmd, cdir, noise) for _ in range(args.trials)]
    finally:
        for d in dirs:
            shutil.rmtree(d, ignore_errors=True)
    print(
        json.dumps(
            {
                "tool": "fmpy",
                "version": fmpy.__version__,
                "python": platform.python_version(),
                "trials": trials,
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
