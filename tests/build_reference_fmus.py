"""Build the FMI 2.0 Co-Simulation Reference FMUs (Modelica Association) with plain `cc`.

    python3 tests/build_reference_fmus.py [--src DIR] [--out DIR]

The sources are not ours and are not in the repository: they come from the read-only `shared/`
tree that lies beside the clone (`<clone>/../shared/third_party/Reference-FMUs`), or beside the
repository a local clone was made from (`git clone /work/main "$(mktemp -d)"`).
`DIPC_REFERENCE_FMUS_SRC` (or `--src`) names another copy. A missing tree is an error, never a
skip: the conformance suite (tests/test_reference_fmus.py) must run in CI.

What the upstream CMake build does for FMI 2.0, written out (no cmake, no network): per model,
compile `<Model>/model.c`, `src/fmi2Functions.c` and `src/cosimulation.c` with
`FMI_VERSION=2 DISABLE_PREFIX` and the include paths `include/` and `<Model>/` into
`binaries/linux64/<Model>.so`, and zip it with `<Model>/FMI2.xml` as `modelDescription.xml`
(Resource also gets `resources/y.txt`). The FMUs land in `target/reference-fmus/` by default.
A model is rebuilt only when a source file is newer than its `.fmu`.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Every FMI 2.0 model of the Reference FMUs (Clocks, Roberts and StateSpace are FMI 3.0 only).
MODELS = ["BouncingBall", "Dahlquist", "Feedthrough", "Resource", "Stair", "VanDerPol"]
ENV_SRC = "DIPC_REFERENCE_FMUS_SRC"


class BuildError(RuntimeError):
    pass


def default_src() -> Path:
    """`$DIPC_REFERENCE_FMUS_SRC`, else the shared tree beside the clone, else the one beside the
    repository the clone was made from (a local `git clone /path/to/repo "$(mktemp -d)"` lands
    where no `shared/` lies beside it, but its origin has one)."""
    env = os.environ.get(ENV_SRC)
    if env:
        return Path(env)
    beside = ROOT.parent / "shared" / "third_party" / "Reference-FMUs"
    if beside.is_dir():
        return beside
    origin = _local_origin()
    if origin is not None:
        candidate = origin.parent / "shared" / "third_party" / "Reference-FMUs"
        if candidate.is_dir():
            return candidate
    return beside


def _local_origin() -> Path | None:
    """The clone's `origin` when it is a directory on this machine (a path or a file:// URL)."""
    try:
        url = subprocess.run(["git", "-C", str(ROOT), "config", "--get", "remote.origin.url"],
                             capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return None
    if url.startswith("file://"):
        url = url[len("file://"):]
    path = Path(url)
    return path.resolve() if url and path.is_absolute() and path.is_dir() else None


def default_out() -> Path:
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "reference-fmus"


def check_src(src: Path) -> None:
    missing = [p for p in ["include/fmi2Functions.h", "src/fmi2Functions.c",
                           "src/cosimulation.c", *(f"{m}/FMI2.xml" for m in MODELS)]
               if not (src / p).exists()]
    if missing:
        raise BuildError(
            f"the Reference-FMUs sources are not at {src} (missing {', '.join(missing[:3])}); "
            f"they are expected in the shared tree beside the clone "
            f"(<clone>/../shared/third_party/Reference-FMUs), beside a local clone's origin, "
            f"or where {ENV_SRC} points")


def build_model(src: Path, out: Path, model: str, cc: str) -> Path:
    fmu = out / f"{model}.fmu"
    sources = [src / model / "model.c", src / "src" / "fmi2Functions.c",
               src / "src" / "cosimulation.c", src / model / "FMI2.xml",
               src / model / "config.h", Path(__file__)]
    if fmu.exists() and all(s.stat().st_mtime <= fmu.stat().st_mtime for s in sources):
        return fmu
    with tempfile.TemporaryDirectory(dir=out) as tmp:
        so = Path(tmp) / f"{model}.so"
        cmd = [cc, "-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall",
               "-Werror=implicit-function-declaration", "-Werror=int-conversion",
               "-DFMI_VERSION=2", "-DDISABLE_PREFIX",
               "-I", str(src / "include"), "-I", str(src / model),
               str(src / model / "model.c"), str(src / "src" / "fmi2Functions.c"),
               str(src / "src" / "cosimulation.c"), "-o", str(so), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)
        if proc.returncode != 0:
            raise BuildError(f"building {model} failed:\n$ {' '.join(cmd)}\n{proc.stderr}")
        part = Path(tmp) / f"{model}.fmu"
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(src / model / "FMI2.xml", "modelDescription.xml")
            z.write(so, f"binaries/linux64/{model}.so")
            if model == "Resource":
                z.write(src / model / "y.txt", "resources/y.txt")
        shutil.move(part, fmu)
    return fmu


def build_all(src: Path | None = None, out: Path | None = None) -> dict[str, Path]:
    """Build every FMI 2.0 Reference FMU; returns model name → `.fmu`. Raises BuildError."""
    src = (src or default_src()).resolve()
    out = (out or default_out()).resolve()
    check_src(src)
    out.mkdir(parents=True, exist_ok=True)
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise BuildError(f"no C compiler `{cc}` on PATH (set CC)")
    return {m: build_model(src, out, m, cc) for m in MODELS}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--src", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    try:
        fmus = build_all(args.src, args.out)
    except BuildError as e:
        print(f"build_reference_fmus: error: {e}", file=sys.stderr)
        return 1
    for path in fmus.values():
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
