"""Loading the compiled kernels: numba's cache folder, and one announced first compile.

numba is imported here, on the first :class:`~covproof.model.world.World`, not
by ``import covproof`` (nor ``import covproof.model``). Compiled machine code
is cached (``@njit(cache=True)``) beside the package when its folder is
writable; in a read-only install ``NUMBA_CACHE_DIR`` is pointed at the user's
cache folder (``$XDG_CACHE_HOME/covproof/numba``, else ``~/.cache/covproof/numba``)
before numba loads, unless the user set it. The first use on a machine
compiles every kernel once (:func:`warm_up`) and says so on stderr; a stamp
file named after the kernels' source and numba's version marks the cache
as warm, so later processes (and spawned campaign workers, which the
parent warms before spawning) only load it.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType
from typing import TextIO

import numpy as np

HERE = Path(__file__).resolve().parent
#: The modules holding compiled kernels (their source names the stamp).
KERNEL_SOURCES = ("kernels.py", "kernels_jump.py")
#: Seconds the first compile takes, as announced to the user (measured: 15.8 s
#: CPU on the project's 2 cores, 33.7 s wall while the machine was at load 8).
COMPILE_SECONDS = 20


def user_cache_dir() -> Path:
    """The user's cache folder for covproof's compiled code."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "covproof" / "numba"


def is_writable(folder: Path) -> bool:
    """Whether files can be created in ``folder`` (created if missing)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK | os.X_OK)


def cache_dir() -> Path:
    """Where numba's cache lives for this process (set ``NUMBA_CACHE_DIR`` if needed).

    The package's own ``__pycache__`` when writable, else the user cache folder.
    An explicit ``NUMBA_CACHE_DIR`` always wins.
    """
    chosen = os.environ.get("NUMBA_CACHE_DIR")
    if chosen:
        return Path(chosen)
    in_tree = HERE / "__pycache__"
    if is_writable(in_tree):
        return in_tree
    # A read-only install: the user's cache, else (a service account or a
    # container user whose home is missing or read-only) the temporary folder.
    fallbacks = (user_cache_dir(), Path(tempfile.gettempdir()) / f"covproof-numba-{os.getuid()}")
    folder = next((f for f in fallbacks if is_writable(f)), None)
    if folder is None:
        folder = Path(tempfile.mkdtemp(prefix="covproof-numba-"))
    else:
        with contextlib.suppress(OSError):  # is_writable made it already
            folder.mkdir(parents=True, exist_ok=True)
    # numba reads this when it is first imported, which is just below.
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    return folder


def stamp_path(folder: Path) -> Path:
    """The file that marks the cache in ``folder`` as holding these kernels."""
    import numba

    digest = hashlib.sha256(numba.__version__.encode())
    digest.update(sys.version.encode())
    for name in KERNEL_SOURCES:
        digest.update((HERE / name).read_bytes())
    return folder / f"covproof-kernels-{digest.hexdigest()[:16]}.stamp"


def kernels() -> tuple[ModuleType, ModuleType]:
    """The kernel modules, compiled (announced once per machine) or loaded from cache."""
    base, jump, _ = prepare(sys.stderr)
    return base, jump


def prepare(stream: TextIO | None) -> tuple[ModuleType, ModuleType, bool]:
    """Make sure the cache holds every kernel; the modules, and whether this call compiled.

    Compiling is announced on ``stream``. A campaign calls this before
    spawning workers, so that they only load the cache.
    """
    folder = cache_dir()
    from covproof.model import kernels as base
    from covproof.model import kernels_jump as jump

    stamp = stamp_path(folder)
    if stamp.exists():
        return base, jump, False
    warm_up(base, jump, stream)
    # an unwritable cache only costs the next process a compile
    with contextlib.suppress(OSError):
        stamp.write_text(f"compiled {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
    return base, jump, True


def warm_up(base: ModuleType, jump: ModuleType, stream: TextIO | None) -> float:
    """Compile (or load) every kernel for the argument types the engine passes; seconds taken."""
    if stream is not None:
        print(
            f"covproof: compiling the engine once, about {COMPILE_SECONDS} s "
            "(cached for later runs)",
            file=stream,
            flush=True,
        )
    start = time.perf_counter()
    verts = np.array([[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]])
    counts = np.array([4], dtype=np.int64)
    boxes = np.array([[0.0, 0.0, 1.0, 1.0]])
    pts = np.array([[2.0, 0.5], [-1.0, -1.0]])
    idx = np.array([0, 0], dtype=np.int64)
    rings = np.array([[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]]])
    ring_counts = np.array([5], dtype=np.int64)
    base.nearest_obstacles(pts, verts, counts, boxes, 1.0)
    base.nearest_boundary_points(pts, idx, verts, counts, rings, ring_counts)
    base.blocked_segments(pts, pts[::-1].copy(), verts, counts, boxes, 0.1)
    base.sensed_links(pts, verts, counts, boxes, 3.3)
    base.pairs_within(pts, 1.0)
    base.ring_locate(rings[0], 0.5, 0.5)
    base.ring_point_at(rings[0], 0.5)
    jump.first_approach(pts, 5.0, 1.0, verts, counts, boxes, rings, ring_counts, 8)
    blocked = np.array([True, False])
    jump.first_link_change(
        pts, pts[::-1].copy(), blocked, 5.0, 0.1, verts, counts, boxes, rings, ring_counts, 8
    )
    return time.perf_counter() - start
