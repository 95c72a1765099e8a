"""The command line every peer loop of the bench shares (bench/fmpy_loop.py,
bench/libcosim_loop.py, bench/ecos_loop.py): the two FMUs, the horizon and step, the trial count
and the controller's law and estimator codes, as `dipc-bench` (bench/src/peers.rs) passes them."""

import argparse


def loop_arguments(doc: str) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--plant", required=True)
    ap.add_argument("--ctrl", required=True)
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--law", type=int, default=2)
    ap.add_argument("--estimator", type=int, default=4)
    return ap
