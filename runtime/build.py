"""Compile generated C into shared libraries, cached by the hash of source, flags and compiler."""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

from .paths import cache_dir

# The flags every emitted file must pass (CasADi's own tests use the same strictness).
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
# No FMA contraction, no fast-math: the host double build is the reference for the float32 one.
HOST_FLAGS = STRICT_FLAGS + ("-O2", "-fPIC", "-ffp-contract=off")


class BuildError(RuntimeError):
    pass


def compiler() -> str:
    cc = os.environ.get("CC", "gcc")
    if shutil.which(cc) is None:
        raise BuildError(f"C compiler '{cc}' not found; install gcc or set CC")
    return cc


@lru_cache(maxsize=None)
def compiler_version(cc: str) -> str:
    return subprocess.run([cc, "--version"], capture_output=True, text=True, check=True).stdout


def compile_shared(sources: list[Path], include_dirs: list[Path], extra_flags: tuple[str, ...] = (),
                   name: str = "lib") -> Path:
    """Build ``sources`` into a shared library in the cache; reuse it when nothing changed."""
    cc = compiler()
    flags = list(HOST_FLAGS) + list(extra_flags)
    h = hashlib.sha256()
    h.update(" ".join([cc, compiler_version(cc)] + flags).encode())
    for src in sources:
        h.update(Path(src).read_bytes())
    for inc in include_dirs:
        for hdr in sorted(Path(inc).glob("*.h")):
            h.update(hdr.name.encode() + hdr.read_bytes())
    target = cache_dir() / f"{name}-{h.hexdigest()[:20]}.so"
    if target.exists():
        return target
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        out = Path(tmp) / target.name
        cmd = [cc, *flags, "-shared", *[f"-I{d}" for d in include_dirs], *map(str, sources),
               "-o", str(out), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise BuildError(f"compiling {', '.join(map(str, sources))} failed:\n{' '.join(cmd)}\n{proc.stderr}")
        os.replace(out, target)  # atomic: a concurrent build sees either nothing or the whole file
    return target
