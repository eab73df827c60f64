"""Safe use of drjit's LLVM backend: find a libLLVM that works before drjit loads one.

drjit 1.5 aborts the whole process (not an exception) when it loads libLLVM 15,
and refuses anything older. So we pick the newest libLLVM >= 16 ourselves, pin it
through ``DRJIT_LIBLLVM_PATH`` and prove it once in a subprocess (cached on disk).
Call :func:`llvm_usable` before the first use of ``drjit.llvm`` or an ``llvm_*``
Mitsuba variant.
"""
from __future__ import annotations

import functools
import json
import os
import re
import subprocess
import sys
from pathlib import Path

MIN_LLVM_MAJOR = 16
LIBRARY_DIRS = ("/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64", "/usr/lib", "/usr/local/lib")
CACHE_FILE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "natsim" / "llvm-probe.json"
PROBE = "import drjit as dr; from drjit.llvm import Float; x = Float([1, 2, 3]); print(float(dr.sum(x * 2)[0]))"


def _major(path: Path) -> int | None:
    match = re.search(r"libLLVM(?:-|\.so\.)(\d+)", path.name)
    return int(match.group(1)) if match else None


def find_libllvm() -> Path | None:
    """The library drjit should use: ``$DRJIT_LIBLLVM_PATH`` if set, else the newest libLLVM >= 16."""
    pinned = os.environ.get("DRJIT_LIBLLVM_PATH")
    if pinned:
        return Path(pinned)
    found = [(m, p) for d in LIBRARY_DIRS for p in Path(d).glob("libLLVM*.so*") if (m := _major(p)) is not None]
    usable = sorted((m, str(p)) for m, p in found if m >= MIN_LLVM_MAJOR)
    return Path(usable[-1][1]) if usable else None


def _probe(library: Path) -> tuple[bool, str]:
    key = f"{library}:{library.stat().st_size}:{library.stat().st_mtime_ns}:{sys.executable}"
    try:
        cached = json.loads(CACHE_FILE.read_text())
        if cached.get("key") == key:
            return bool(cached["ok"]), str(cached["detail"])
    except (OSError, ValueError, KeyError):
        pass
    env = dict(os.environ, DRJIT_LIBLLVM_PATH=str(library))
    try:
        run = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=120)
        ok = run.returncode == 0 and run.stdout.strip() == "12.0"
        detail = "" if ok else (run.stderr.strip().splitlines() or [f"exit code {run.returncode}"])[-1]
    except subprocess.TimeoutExpired:
        ok, detail = False, "the probe timed out"
    try:
        CACHE_FILE.parent.mkdir(parents=True, exist_ok=True)
        CACHE_FILE.write_text(json.dumps({"key": key, "ok": ok, "detail": detail}))
    except OSError:
        pass
    return ok, detail


@functools.lru_cache(maxsize=1)
def llvm_status() -> tuple[bool, str]:
    """(usable, reason): whether drjit's LLVM backend can run here, and why not.

    On success ``DRJIT_LIBLLVM_PATH`` is pinned for this process, so drjit loads
    exactly the library that was proven.
    """
    library = find_libllvm()
    if library is None:
        return False, f"no libLLVM >= {MIN_LLVM_MAJOR} found (drjit aborts on LLVM 15 and refuses older)"
    if not library.is_file():
        return False, f"DRJIT_LIBLLVM_PATH={library} does not exist"
    major = _major(library)
    if major is not None and major < MIN_LLVM_MAJOR:
        return False, f"{library} is LLVM {major}; drjit needs LLVM >= {MIN_LLVM_MAJOR}"
    ok, detail = _probe(library)
    if not ok:
        return False, f"drjit could not use {library}: {detail}"
    os.environ["DRJIT_LIBLLVM_PATH"] = str(library)
    return True, str(library)


def llvm_usable() -> bool:
    """True when drjit's LLVM backend works here (see :func:`llvm_status`)."""
    return llvm_status()[0]
