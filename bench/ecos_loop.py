#!/usr/bin/env python3
"""The Ecos baseline of the dipc bench: the closed loop of DipcPlant and FlqgController in Ecos's
C++ fixed-step master (ecospy), without logging, with its CSV writer, or with every FMU in its own
`proxyfmu` process, and the wall time of the stepping printed as JSON in the shape of
bench/fmpy_loop.py's report.

Called by `cargo run --release -p dipc-bench`; not a pytest test. The loop is
bench/libcosim_loop.py's: the plant's theta0..2 connected to the controller's y_theta0..2, `u`
back to the plant, Ts = the step, law and estimator through the Integer codes, theta1 = theta2 =
pi/6 at the start, no noise (Ecos has no noise source either). Ecos's fixed-step algorithm steps
both FMUs over [t, t+h] with the values of t (Jacobi), in parallel on a TBB thread pool (its C API
has no switch for that). Only `sim.step(n)` is timed: one C call that runs all n steps, so Python
costs nothing per step.

Modes (--mode): `none` logs nothing; `csv` adds Ecos's CSV writer in its default configuration
(every variable of both FMUs, parameters included, at every step, 6 decimals) into a temporary
directory, removed afterwards; `proxyfmu` loads each FMU through `proxyfmu://localhost?file=...`,
Ecos's out-of-process execution: one child process per FMU instance, every FMI call over a Unix
domain socket. ecospy 0.7.2's wheel ships the `proxyfmu` executable without its exec bit; so that
the row runs on a fresh venv without touching it, the script copies it into a temporary directory
with the bit set and puts that first on PATH (Ecos starts it by name through the shell).

So that a broken connection cannot post a fast time, every trial's final plant state must equal
that of a Jacobi loop of the same FMUs driven by fmpy (run once, untimed) within --tolerance rad,
and theta1 must have left its start value with both links near upright; with --mode csv the CSV
must have one row per step and its last row the same theta1 (to its 6 printed decimals). A failed
check exits non-zero with the numbers, and the bench shows the row as skipped.

Usage: ecos_loop.py --plant DipcPlant.fmu --ctrl FlqgController.fmu [--stop 10] [--step 0.001]
                    [--trials 3] [--law 2] [--estimator 4] [--mode none|csv|proxyfmu]
                    [--tolerance 1e-9]
"""

import csv
import json
import math
import os
import platform
import shutil
import stat
import sys
import tempfile
import time

from peer_args import loop_arguments

START = math.pi / 6
# The final link angles must stay this close to upright: a loop whose command never reaches the
# plant falls over within a second (|theta1|, |theta2| of order 1 rad and beyond). theta0 is the
# cart's position in metres, left out.
BOUND_RAD = 0.5
# theta1 must have moved at least this far from pi/6 (a loop that never stepped stays there).
MOVED_RAD = 0.1
# The CSV writer prints "%f": six decimals.
CSV_TOLERANCE = 5e-7 + 1e-12

POSITIONS = ("theta0", "theta1", "theta2")


def reference_final_theta(args):
    """The final positions of an fmpy Jacobi loop with Ecos's semantics: outputs go to inputs in
    initialization mode and after it, then at each step both FMUs step over [t, t+h] from the
    values at t and outputs go to inputs again."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy_loop import instance, vrs

    pmd, cmd = read_model_description(args.plant), read_model_description(args.ctrl)
    dirs = [extract(args.plant), extract(args.ctrl)]
    try:
        plant = instance(FMU2Slave, pmd, dirs[0], "plant")
        ctrl = instance(FMU2Slave, cmd, dirs[1], "ctrl")
        p_y, p_u = vrs(pmd, list(POSITIONS)), vrs(pmd, ["u"])
        c_y, c_u = vrs(cmd, [f"y_{s}" for s in POSITIONS]), vrs(cmd, ["u"])
        plant.setReal(vrs(pmd, ["theta1_start", "theta2_start"]), [START, START])
        ctrl.setReal(vrs(cmd, ["Ts"]), [args.step])
        ctrl.setInteger(vrs(cmd, ["law_code", "estimator_code"]), [args.law, args.estimator])

        def transfer():
            ctrl.setReal(c_y, plant.getReal(p_y))
            plant.setReal(p_u, ctrl.getReal(c_u))

        for f in (plant, ctrl):
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
        transfer()
        for f in (plant, ctrl):
            f.exitInitializationMode()
        transfer()
        h = args.step
        for k in range(steps_of(args)):
            plant.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            ctrl.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            transfer()
        final = plant.getReal(p_y)
        for f in (plant, ctrl):
            f.terminate()
            f.freeInstance()
        return list(final)
    finally:
        for d in dirs:
            shutil.rmtree(d, ignore_errors=True)


def steps_of(args):
    return int(round(args.stop / args.step))


def runnable_proxyfmu(scratch):
    """A directory holding an executable `proxyfmu` (ecospy's own if it has the exec bit, else
    a copy in `scratch`), for the front of PATH."""
    import ecospy

    shipped = os.path.join(os.path.dirname(ecospy.__file__), "binaries", "proxyfmu")
    if not os.path.isfile(shipped):
        raise SystemExit(f"ecospy has no proxyfmu executable at {shipped}")
    if os.access(shipped, os.X_OK):
        return os.path.dirname(shipped), False
    copy = os.path.join(scratch, "proxyfmu")
    shutil.copy(shipped, copy)
    os.chmod(copy, os.stat(copy).st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return scratch, True


def build_structure(args, uri_prefix):
    from ecospy import EcosSimulationStructure

    ss = EcosSimulationStructure()
    ss.add_model("plant", uri_prefix + args.plant)
    ss.add_model("ctrl", uri_prefix + args.ctrl)
    for s in POSITIONS:
        ss.make_real_connection(f"plant::{s}", f"ctrl::y_{s}")
    ss.make_real_connection("ctrl::u", "plant::u")
    ss.add_parameter_set(
        "bench",
        {
            "plant::theta1_start": START,
            "plant::theta2_start": START,
            "ctrl::Ts": args.step,
            "ctrl::law_code": args.law,
            "ctrl::estimator_code": args.estimator,
        },
    )
    return ss


def trial(args, uri_prefix, csv_path):
    from ecospy import EcosLib, EcosSimulation

    n = steps_of(args)
    with build_structure(args, uri_prefix) as ss, EcosSimulation(
        structure=ss, step_size=args.step
    ) as sim:
        if csv_path is not None:
            sim.add_csv_writer(csv_path)
        if not sim.init(parameter_set="bench"):
            raise SystemExit(f"Ecos init failed: {EcosLib.get_last_error()}")
        # ecospy's step() returns the time reached, not a status; a failure shows as a short time.
        t0 = time.perf_counter()
        reached = sim.step(n)
        wall = time.perf_counter() - t0
        if abs(reached - args.stop) > 0.5 * args.step:
            raise SystemExit(f"Ecos stopped at t = {reached}, not {args.stop}: "
                             f"{EcosLib.get_last_error()}")
        final = [sim.get_real(f"plant::{s}") for s in POSITIONS]
        u = sim.get_real("ctrl::u")
        sim.terminate()  # flushes and closes the CSV file
    return {"wall_s": wall, "steps": n, "final_theta": final, "final_u": u}


def check_state(final, reference, tolerance):
    """The number the report shows; raises SystemExit when the loop did not run as it should."""
    diff = max(abs(a - b) for a, b in zip(final, reference))
    if diff > tolerance:
        raise SystemExit(f"final theta {final} differs from the fmpy Jacobi reference "
                         f"{reference} by {diff:.3g} rad > {tolerance:g}: the loop is not the "
                         f"bench's closed loop")
    if abs(final[1] - START) < MOVED_RAD or max(abs(x) for x in final[1:]) > BOUND_RAD:
        raise SystemExit(f"final theta {final}: theta1 did not leave pi/6 or the pendulum "
                         f"is not upright (bound {BOUND_RAD} rad)")
    return diff


def check_csv(csv_path, result):
    """The CSV writer logged every step, and its last row holds the final theta1."""
    with open(csv_path, newline="") as f:
        rows = csv.reader(f, skipinitialspace=True)
        header = next(rows)
        col = header.index("plant::theta1[REAL]")
        count, last = 0, None
        for last in rows:
            count += 1
    if count < result["steps"] or last is None:
        raise SystemExit(f"{csv_path}: {count} rows for {result['steps']} steps")
    logged = float(last[col])
    if abs(logged - result["final_theta"][1]) > CSV_TOLERANCE:
        raise SystemExit(f"{csv_path}: last theta1 {logged} != final {result['final_theta'][1]}")
    result["logged_bytes"] = os.path.getsize(csv_path)
    result["logged_rows"] = count


def run_trials(args, scratch):
    uri_prefix, note = "", ""
    if args.mode == "proxyfmu":
        where, copied = runnable_proxyfmu(scratch)
        os.environ["PATH"] = where + os.pathsep + os.environ.get("PATH", "")
        uri_prefix = "proxyfmu://localhost?file="
        note = "; proxyfmu given its exec bit in a temp copy" if copied else ""
        # Each proxyfmu process writes logs/<instance>.txt into its working directory, which it
        # inherits: keep that out of the caller's (the repository's) tree.
        os.chdir(scratch)
    reference = reference_final_theta(args)
    trials, worst = [], 0.0
    for i in range(args.trials):
        csv_path = os.path.join(scratch, f"trial{i}.csv") if args.mode == "csv" else None
        result = trial(args, uri_prefix, csv_path)
        worst = max(worst, check_state(result["final_theta"], reference, args.tolerance))
        if csv_path is not None:
            check_csv(csv_path, result)
            os.remove(csv_path)
        trials.append(result)
    check = (f"final theta = fmpy Jacobi reference within {args.tolerance:g} rad "
             f"(largest difference {worst:.1e} rad){note}")
    return trials, check


def main():
    ap = loop_arguments(__doc__)
    ap.add_argument("--mode", choices=["none", "csv", "proxyfmu"], default="none")
    ap.add_argument("--tolerance", type=float, default=1e-9)
    args = ap.parse_args()
    # Absolute, so that the proxyfmu mode can run in its scratch directory.
    args.plant, args.ctrl = os.path.abspath(args.plant), os.path.abspath(args.ctrl)

    try:
        from importlib.metadata import version
        from ecospy import EcosLib
    except (ImportError, OSError) as e:
        # OSError: libecosc.so found but not loadable (Debian's libtbb12 missing).
        print(json.dumps({"skipped": f"ecospy is not importable: {e}"}))
        return 0
    EcosLib.set_log_level("warn")

    scratch = tempfile.mkdtemp(prefix="ecos_bench_")
    cwd = os.getcwd()
    try:
        trials, check = run_trials(args, scratch)
    finally:
        os.chdir(cwd)
        shutil.rmtree(scratch, ignore_errors=True)
    print(
        json.dumps(
            {
                "tool": "ecospy",
                "version": version("ecospy"),
                "python": platform.python_version(),
                "check": check,
                "trials": trials,
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
