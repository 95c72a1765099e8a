"""Build the project's FMI 2.0 Co-Simulation conformance FMUs with the stock C compiler.

    python3 tests/conformance/build_fmus.py [--out DIR]

Each model is a folder here with `model.c` and `modelDescription.xml` (and `resources/` when it
reads files); every one links the same FMI layer, `fmi2_cosim.c`. The FMUs are written to
`<target>/conformance-fmus/<Model>.fmu` (`CARGO_TARGET_DIR` or `target/`), rebuilt only when a
source is newer. Warnings are errors: the set is small and must stay clean.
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

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
SHARED = [HERE / "fmi2_cosim.c", HERE / "model.h", HERE / "fmi2_types.h"]
MODELS = sorted(p.name for p in HERE.iterdir() if (p / "model.c").is_file())


class BuildError(RuntimeError):
    pass


def default_out() -> Path:
    return Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "conformance-fmus"


def _sources(model: str) -> list[Path]:
    d = HERE / model
    resources = sorted(p for p in (d / "resources").rglob("*") if p.is_file())
    return [d / "model.c", d / "modelDescription.xml", *resources, *SHARED, Path(__file__)]


def build_model(model: str, out: Path, cc: str) -> Path:
    fmu = out / f"{model}.fmu"
    sources = _sources(model)
    if fmu.exists() and all(s.stat().st_mtime <= fmu.stat().st_mtime for s in sources):
        return fmu
    d = HERE / model
    with tempfile.TemporaryDirectory(dir=out) as tmp:
        so = Path(tmp) / f"{model}.so"
        cmd = [cc, "-std=c11", "-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall",
               "-Wextra", "-Werror", "-I", str(HERE), str(HERE / "fmi2_cosim.c"),
               str(d / "model.c"), "-o", str(so), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)
        if proc.returncode != 0:
            raise BuildError(f"building {model} failed:\n$ {' '.join(cmd)}\n{proc.stderr}")
        part = Path(tmp) / f"{model}.fmu"
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(d / "modelDescription.xml", "modelDescription.xml")
            z.write(so, f"binaries/linux64/{model}.so")
            for res in sorted((d / "resources").rglob("*")):
                if res.is_file():
                    z.write(res, f"resources/{res.relative_to(d / 'resources').as_posix()}")
        shutil.move(part, fmu)
    return fmu


def build_all(out: Path | None = None) -> dict[str, Path]:
    """Every conformance FMU; returns model name → `.fmu`. Raises BuildError."""
    out = (out or default_out()).resolve()
    out.mkdir(parents=True, exist_ok=True)
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise BuildError(f"no C compiler `{cc}` on PATH (set CC)")
    return {m: build_model(m, out, cc) for m in MODELS}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    try:
        fmus = build_all(args.out)
    except BuildError as e:
        print(f"conformance build: error: {e}", file=sys.stderr)
        return 1
    for path in fmus.values():
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
