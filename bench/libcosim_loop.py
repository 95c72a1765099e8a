#!/usr/bin/env python3
"""The OSP libcosim baseline of the dipc bench: the closed loop of DipcPlant and FlqgController in
libcosim's C++ fixed-step master (libcosimpy), with or without libcosim's file observer, and the
wall time of the stepping printed as JSON in the shape of bench/fmpy_loop.py's report.

Called by `cargo run --release -p dipc-bench`; not a pytest test. The loop is the bench's
paper_realistic loop as far as libcosim can express it: the controller's `y_theta0..2` connected
to the plant's positions, `u` back to the plant, Ts = the step, law and estimator through the
Integer codes (libcosim drops Enumerations), theta1 = theta2 = pi/6 at the start. libcosim has no
measurement noise and no stimuli, so the positions arrive exact; the FMUs' work per step is the
same (the noise costs the dipc master a few ns per sample). libcosim's fixed-step algorithm steps
both FMUs over [t, t+h] with the values of t (Jacobi), where dipc's default is Gauss-Seidel; the
number of FMI calls per step is the same. Only `execution.step(n)` is timed: one C call that runs
all n steps inside libcosim, so Python costs nothing per step. With `--observer file` libcosim's
file observer writes every variable of both FMUs at every step as CSV into a temporary directory
(its default configuration), which is removed afterwards.

Usage: libcosim_loop.py --plant DipcPlant.fmu --ctrl FlqgController.fmu [--stop 10]
                        [--step 0.001] [--trials 3] [--law 2] [--estimator 4]
                        [--observer none|file]
"""

import json
import math
import os
import platform
import shutil
import sys
import tempfile
import time

from peer_args import loop_arguments


def trial(args, log_dir):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    from libcosimpy.CosimEnums import CosimVariableType

    n = int(round(args.stop / args.step))
    ex = CosimExecution.from_step_size(step_size=round(args.step * 1e9))  # nanoseconds
    p = ex.add_local_slave(CosimLocalSlave(fmu_path=args.plant, instance_name="plant"))
    c = ex.add_local_slave(CosimLocalSlave(fmu_path=args.ctrl, instance_name="ctrl"))
    pv = {v.name.decode(): v.reference for v in ex.slave_variables(p)}
    cv = {v.name.decode(): v.reference for v in ex.slave_variables(c)}
    for s in ("theta0", "theta1", "theta2"):
        if ex.connect_real_variables(p, pv[s], c, cv[f"y_{s}"]) != 0:
            raise SystemExit(f"cannot connect plant.{s} -> ctrl.y_{s}")
    if ex.connect_real_variables(c, cv["u"], p, pv["u"]) != 0:
        raise SystemExit("cannot connect ctrl.u -> plant.u")
    ok = all(
        [
            ex.real_initial_value(p, pv["theta1_start"], math.pi / 6),
            ex.real_initial_value(p, pv["theta2_start"], math.pi / 6),
            ex.real_initial_value(c, cv["Ts"], args.step),
            ex.integer_initial_value(c, cv["law_code"], args.law),
            ex.integer_initial_value(c, cv["estimator_code"], args.estimator),
        ]
    )
    if not ok:
        raise SystemExit("libcosim refused an initial value")
    # Read the final state through a last-value observer (cheap: it keeps one value per variable).
    last = CosimObserver.create_last_value()
    ex.add_observer(last)
    if log_dir is not None:
        ex.add_observer(CosimObserver.create_to_dir(log_dir))

    t0 = time.perf_counter()
    if not ex.step(n):
        from libcosimpy._internal import get_last_error_message

        raise SystemExit(f"libcosim step failed: {get_last_error_message()}")
    wall = time.perf_counter() - t0

    final = last.last_real_values(p, [pv["theta0"], pv["theta1"], pv["theta2"]])
    u = last.last_real_values(c, [cv["u"]])[0]
    logged = 0
    if log_dir is not None:
        del ex  # flushes and closes the observer's files
        for root, _dirs, files in os.walk(log_dir):
            logged += sum(os.path.getsize(os.path.join(root, f)) for f in files)
    return {"wall_s": wall, "steps": n, "final_theta": list(final), "final_u": u,
            "logged_bytes": logged}


def main():
    ap = loop_arguments(__doc__)
    ap.add_argument("--observer", choices=["none", "file"], default="none")
    args = ap.parse_args()

    try:
        from importlib.metadata import version
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    except ImportError as e:
        print(json.dumps({"skipped": f"libcosimpy is not importable: {e}"}))
        return 0
    log_output_level(CosimLogLevel.ERROR)

    trials = []
    for _ in range(args.trials):
        log_dir = tempfile.mkdtemp(prefix="libcosim_obs_") if args.observer == "file" else None
        try:
            trials.append(trial(args, log_dir))
        finally:
            if log_dir is not None:
                shutil.rmtree(log_dir, ignore_errors=True)
    print(
        json.dumps(
            {
                "tool": "libcosimpy",
                "version": version("libcosimpy"),
                "python": platform.python_version(),
                "trials": trials,
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
