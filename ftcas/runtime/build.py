"""Compile C sources into a shared library with the system compiler, cached by content hash.

The cache key covers every source byte, the compiler command and the flags, so an unchanged
model is never rebuilt and a changed one never reuses a stale library.
"""
from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ..errors import FtcasError

# -fno-semantic-interposition: in a shared library, calls to its own global functions (CasADi's helpers such
# as casadi_sq) go through the PLT and are never inlined unless the library promises not to be interposed
# (7 % of a tire's step). -O3 and -fno-math-errno (sqrt inline, no errno to set: the step tests for NaN itself)
# keep IEEE arithmetic, so the same bits as -O2 (or -O1, the tests'), some 3-5 % faster a tire's step (fifteenth
# session: rt 130 -> 125 us, standard 339 -> 332)
DEFAULT_FLAGS = ("-O3", "-fPIC", "-shared", "-std=c99", "-Wall", "-Wno-unused-variable",
                 "-Wno-unused-parameter", "-Wno-unused-but-set-variable", "-fno-fast-math", "-fno-math-errno",
                 "-fno-semantic-interposition")


class BuildError(FtcasError, RuntimeError):
    """No C compiler, or the compiler rejected generated or shipped code."""


@dataclass(frozen=True)
class BuildResult:
    library: Path
    cached: bool
    seconds: float


def cache_dir() -> Path:
    """Where compiled libraries live: $FTCAS_CACHE, else ~/.cache/ftcas."""
    root = os.environ.get("FTCAS_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "ftcas")
    path = Path(root)
    path.mkdir(parents=True, exist_ok=True)
    return path


def optimisation_flag() -> str:
    """-O level; tests set FTCAS_OPT=-O1 to keep compile time down."""
    return os.environ.get("FTCAS_OPT", "-O3")


@lru_cache(maxsize=None)
def host_flags() -> tuple[str, ...]:
    """Instruction-set flags for libraries that run on this machine alone (the simulation's, loaded here), never
    for those that travel (FMUs, exported sources): -mavx2 on an x86-64 Linux processor that has AVX2. The same
    bits as the portable build: C in ISO mode (-std=c99) contracts no a * b + c into fused multiply-adds, and
    -mavx2 brings none; the kernels' vector code then takes four lanes (fifteenth session: a rolling tire's step
    3.5-4.5 % faster). FTCAS_PORTABLE=1 leaves it out."""
    if os.environ.get("FTCAS_PORTABLE") == "1" or not sys.platform.startswith("linux") \
            or platform.machine() not in ("x86_64", "AMD64"):
        return ()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return ("-mavx2",) if "avx2" in line.split() else ()
    except OSError:
        pass
    return ()


def compiler() -> str:
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        raise BuildError(f"C compiler {cc!r} not found; install gcc or set CC to a C99 compiler")
    return cc


def build_shared(sources: dict[str, str], name: str, include_dirs: tuple[Path, ...] = (),
                 extra_flags: tuple[str, ...] = (), host_only: bool = False) -> BuildResult:
    """Compile ``sources`` (file name -> C text) into ``<cache>/<name>-<hash>.so``.

    Returns the library path and whether it came from the cache. Header files among
    ``sources`` are written next to the C files but not compiled on their own. ``host_only``: the
    library runs on this machine alone, so it may use this processor's instruction set (host_flags).
    """
    import time

    cc = compiler()
    flags = [f for f in DEFAULT_FLAGS if not f.startswith("-O")] + [optimisation_flag(), *extra_flags,
                                                                     *(host_flags() if host_only else ())]
    digest = hashlib.sha256()
    for fname in sorted(sources):
        digest.update(fname.encode())
        digest.update(b"\0")
        digest.update(sources[fname].encode())
        digest.update(b"\0")
    for inc in include_dirs:
        for header in sorted(Path(inc).glob("*.h")):
            digest.update(header.name.encode())
            digest.update(header.read_bytes())
    digest.update(" ".join([cc, *flags]).encode())
    key = digest.hexdigest()[:20]
    lib = cache_dir() / f"{name}-{key}.so"
    if lib.exists():
        return BuildResult(lib, True, 0.0)

    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="ftcas-build-") as tmp:
        tmpdir = Path(tmp)
        c_files = []
        for fname, text in sources.items():
            (tmpdir / fname).write_text(text)
            if fname.endswith(".c"):
                c_files.append(str(tmpdir / fname))
        out = tmpdir / lib.name
        cmd = [cc, *flags, *[f"-I{d}" for d in include_dirs], f"-I{tmpdir}", "-o", str(out), *c_files, "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise BuildError(f"C compilation of {name} failed ({' '.join(cmd[:3])} ...):\n{proc.stderr[-4000:]}")
        # atomic publish: concurrent test workers may build the same key
        partial = lib.with_suffix(f".{os.getpid()}.tmp")
        shutil.copy2(out, partial)
        os.replace(partial, lib)
    return BuildResult(lib, False, time.perf_counter() - start)
