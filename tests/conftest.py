"""Shared fixtures of the fmpy validation suite: where the FMUs and `dipc` are, and how to call it.

Missing artifacts are failures, not skips: `tests/run_python.sh` builds them when absent, so a
missing FMU means the build is broken. Nothing here downloads anything.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
sys.path.insert(0, str(TESTS))

# The comparison tolerance of the issue: every logged signal, absolute.
ATOL = 1e-9


def _need(path: Path, what: str) -> Path:
    if not path.exists():
        pytest.fail(f"{what} not found at {path}: run `cargo xtask fmu` and "
                    f"`cargo build --release -p dipc-cli` (tests/run_python.sh does both)")
    return path


@pytest.fixture(scope="session")
def fmu_dir() -> Path:
    return Path(os.environ.get("DIPC_FMU_DIR", ROOT / "target" / "fmu")).resolve()


@pytest.fixture(scope="session")
def plant_fmu(fmu_dir) -> Path:
    return _need(fmu_dir / "DipcPlant.fmu", "DipcPlant.fmu")


@pytest.fixture(scope="session")
def controller_fmu(fmu_dir) -> Path:
    return _need(fmu_dir / "FlqgController.fmu", "FlqgController.fmu")


@pytest.fixture(scope="session")
def dipc_bin() -> Path:
    return _need(Path(os.environ.get("DIPC_BIN", ROOT / "target" / "release" / "dipc")).resolve(),
                 "the dipc runner")


class Dipc:
    """Thin wrapper over the `dipc` CLI; every call is checked and its output kept for messages."""

    def __init__(self, exe: Path, fmu_dir: Path):
        self.exe = exe
        self.fmu_dir = fmu_dir

    def _search(self, exp: Path) -> list:
        # Scripts name ../../target/fmu/*.fmu relative to themselves; the FMU search path lets
        # them find the FMUs in DIPC_FMU_DIR too (a relative path that exists still wins).
        return ["--fmu-path", self.fmu_dir] if Path(exp).suffix == ".dipc" else []

    def call(self, *args, check=True, env=None, timeout=900) -> subprocess.CompletedProcess:
        full_env = dict(os.environ)
        full_env.update(env or {})
        full_env.setdefault("NO_COLOR", "1")
        proc = subprocess.run([str(self.exe), *map(str, args)], capture_output=True, text=True,
                              env=full_env, timeout=timeout, stdin=subprocess.DEVNULL)
        if check and proc.returncode != 0:
            pytest.fail(f"`dipc {' '.join(map(str, args))}` exited {proc.returncode}\n"
                        f"stdout:\n{proc.stdout}\nstderr:\n{proc.stderr}")
        return proc

    def plan(self, exp: Path) -> dict:
        return json.loads(self.call("plan", exp, "--json", *self._search(exp)).stdout)

    def run(self, exp: Path, out: Path, **kw) -> subprocess.CompletedProcess:
        return self.call("run", exp, "--out", out, *self._search(exp), **kw)


@pytest.fixture(scope="session")
def dipc(dipc_bin, fmu_dir) -> Dipc:
    return Dipc(dipc_bin, fmu_dir)


@pytest.fixture(scope="session")
def examples() -> list[Path]:
    return sorted((ROOT / "examples").glob("*.dipc"))


def write_plan(path: Path, plan: dict) -> Path:
    path.write_text(json.dumps(plan, indent=2))
    return path


def base_plan(name: str, instances: list[tuple[str, Path]], stop: float, step: float = 1e-3) -> dict:
    """A minimal plan (plan/src/lib.rs) that the tests extend; logs every output of every instance."""
    return {
        "version": 1,
        "name": name,
        "instances": [{"name": n, "fmu": str(p)} for n, p in instances],
        "parameters": [],
        "connections": [],
        "stimuli": [],
        "events": [],
        "simulation": {"start": 0.0, "stop": stop, "step": step, "algorithm": "gauss_seidel"},
        "logging": {"file": "{run}.mcap", "variables": [], "decimation": 1},
        "metrics": [],
        "expectations": [],
        "runs": [{"name": "main", "overrides": [], "seed_offset": 0, "labels": {}}],
    }


def ref(instance: str, variable: str) -> dict:
    return {"instance": instance, "variable": variable}


# --- a third-party FMU built with pythonfmu ---------------------------------------------------

def libpython() -> str:
    lib = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    if not lib.exists():
        pytest.fail(f"this Python has no shared libpython ({lib}); pythonfmu FMUs need one")
    return str(lib)


def build_pythonfmu(tmp_path_factory, source: str, model: str) -> Path:
    """`tests/<source>` built with pythonfmu as `<model>.fmu` (its class is `<model>`)."""
    d = tmp_path_factory.mktemp(f"pythonfmu_{model}")
    shutil.copy(TESTS / source, d / f"{model}.py")
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", f"{model}.py", "-d", "out"],
                   cwd=d, check=True, capture_output=True, stdin=subprocess.DEVNULL)
    fmu = d / "out" / f"{model}.fmu"
    assert fmu.exists()
    return fmu


@pytest.fixture(scope="session")
def gain_fmu(tmp_path_factory) -> Path:
    return build_pythonfmu(tmp_path_factory, "pyfmu_gain.py", "Gain")


def preload_env() -> dict:
    return {"LD_PRELOAD": libpython()}


