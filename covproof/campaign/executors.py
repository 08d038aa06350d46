"""Where a campaign's batches run: in-process, local spawned workers, or Dask.

Every worker turns example indices into layouts the same way: example ``i``
of seed ``s`` is the byte string drawn from ``random.Random(f"covproof:{s}:{i}")``,
fed to the layout strategy through hypothesis' ``fuzz_one_input``. So which
worker evaluates which example, and how many workers there are, never changes
what any example is. (Forked workers that inherit a hypothesis run would draw
identical examples; here nothing is drawn from hypothesis' own random state,
and local workers are spawned, not forked.)

The executors share one small interface (:class:`Executor`): ``submit`` a
:class:`BatchTask`, wait for its ``result``, ``restart`` after a worker died.
A dead worker surfaces as :class:`WorkerDied` whichever executor ran it.
"""

from __future__ import annotations

import multiprocessing
import os
import random
import signal
import threading
import time
import traceback
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Protocol

from covproof.errors import InputError
from covproof.layout import Layout
from covproof.params import Params
from covproof.verdicts import Verdict

#: Bytes per example: several times what the largest layout draws, so an
#: example never runs out of input (an overrun would be an invalid example).
BUFFER_BYTES = 2048

#: Seconds to wait for a Dask scheduler before calling the address unreachable.
CONNECT_TIMEOUT = 5.0

#: Address-space limit of each local worker process, MiB. A layout that makes
#: the engine allocate without bound (one took 17 GB) then raises MemoryError
#: in its worker, an ERR counterexample, instead of exhausting the machine.
WORKER_MEMORY_MB = 4096

Evaluator = Callable[[Params, Layout], tuple[Verdict, ...]]

#: The error text of an example that exhausted its worker's memory.
MEMORY_ERROR = "MemoryError: the evaluation exceeded the worker's memory limit"


@dataclass(frozen=True, slots=True)
class PropertyOutcome:
    """One property's verdict on one example, without the heavy details."""

    code: str
    verdict: str
    margin: float | None
    message: str


@dataclass(frozen=True, slots=True)
class ExampleResult:
    """What one example gave.

    Attributes
    ----------
    index
        Example index in the campaign.
    outcomes
        One per property checked (empty when ``error`` or ``invalid``).
    error
        The evaluator's traceback if it raised, else ``None``.
    invalid
        The input bytes did not make a layout (should not happen).
    seconds
        Wall time of the evaluation.
    outside
        The layout- and run-level preconditions this run breaks (empty: inside).
    """

    index: int
    outcomes: tuple[PropertyOutcome, ...] = ()
    error: str | None = None
    invalid: bool = False
    seconds: float = 0.0
    outside: tuple[str, ...] = ()

    def violated(self, codes: tuple[str, ...]) -> tuple[str, ...]:
        """Codes among ``codes`` violated here, inside the preconditions or not."""
        return tuple(o.code for o in self.outcomes if o.code in codes and o.verdict == "violated")

    def failing(self, codes: tuple[str, ...], include_outside: bool = False) -> tuple[str, ...]:
        """Codes among ``codes`` that make this a counterexample, and ``"ERR"`` if the evaluator raised.

        A violation on a run outside the preconditions counts only with
        ``include_outside`` (``covproof check --outside``).
        """
        if self.error is not None:
            return ("ERR",)
        if self.outside and not include_outside:
            return ()
        return self.violated(codes)


@dataclass(frozen=True, slots=True)
class SearchSpec:
    """Everything a worker needs to turn an index into a verdict (picklable).

    Attributes
    ----------
    params
        The parameter set under test.
    options
        A :class:`covproof.generators.LayoutOptions`.
    seed
        The campaign seed.
    evaluator
        ``evaluator(params, layout) -> verdicts``; a module-level function or
        a picklable object.
    codes
        Property codes whose violation stops the search.
    include_outside
        A violation on a run outside the preconditions stops it too.
    """

    params: Params
    options: Any
    seed: int
    evaluator: Evaluator
    codes: tuple[str, ...]
    include_outside: bool = False

    def is_failing(self, result: ExampleResult) -> bool:
        """Whether ``result`` is a counterexample of this search."""
        return bool(result.failing(self.codes, self.include_outside))


@dataclass(frozen=True, slots=True)
class BatchTask:
    """Examples ``start`` to ``stop - 1`` of a campaign."""

    spec: SearchSpec
    batch: int
    start: int
    stop: int


@dataclass(frozen=True, slots=True)
class BatchResult:
    """A batch's results in index order, up to and including its first failure."""

    batch: int
    results: tuple[ExampleResult, ...]
    worker: str


class WorkerDied(Exception):
    """A worker process died (or the Dask scheduler gave up on the task)."""


class WorkerStartError(RuntimeError):
    """Worker processes cannot start at all: a set-up problem, not a finding."""


def example_buffer(seed: int, index: int) -> bytes:
    """The input bytes of example ``index`` of campaign ``seed``."""
    return random.Random(f"covproof:{seed}:{index}").randbytes(BUFFER_BYTES)


_DECODERS: dict[tuple[Params, Any], Callable[[bytes], Layout | None]] = {}


def layout_decoder(params: Params, options: Any) -> Callable[[bytes], Layout | None]:
    """``bytes -> Layout`` through the layout strategy (cached per process).

    Uses hypothesis' public ``fuzz_one_input``: the test body only captures
    the drawn layout, so no evaluation happens inside hypothesis.
    """
    key = (params, options)
    decoder = _DECODERS.get(key)
    if decoder is not None:
        return decoder
    from hypothesis import HealthCheck, given, settings

    from covproof.generators import layouts_from_options

    captured: list[Layout] = []

    @settings(database=None, deadline=None, suppress_health_check=list(HealthCheck))
    @given(layouts_from_options(params, options))
    def capture(layout: Layout) -> None:
        captured.append(layout)

    def decode(buffer: bytes) -> Layout | None:
        captured.clear()
        capture.hypothesis.fuzz_one_input(buffer)  # type: ignore[attr-defined]
        return captured[-1] if captured else None

    _DECODERS[key] = decode
    return decode


def summarize(verdicts: tuple[Verdict, ...]) -> tuple[PropertyOutcome, ...]:
    """Drop the details of verdicts so results are cheap to send back."""
    return tuple(
        PropertyOutcome(v.code, v.verdict, None if v.margin is None else float(v.margin), v.message)
        for v in verdicts
    )


def run_outside(params: Params, layout: Layout, verdicts: tuple[Verdict, ...]) -> tuple[str, ...]:
    """The layout- and run-level preconditions a run breaks (empty: inside).

    From the PRM verdict among ``verdicts`` (layout and run), else from the
    layout alone (a custom evaluator that does not report PRM).
    """
    try:
        from covproof.properties import layout_outside, verdict_outside
    except ImportError:
        return ()
    prm = next((v for v in verdicts if v.code == "PRM" and v.details), None)
    if prm is not None and "items" in prm.details:
        return verdict_outside(prm)
    return layout_outside(params, layout)


def evaluate_index(spec: SearchSpec, index: int) -> ExampleResult:
    """Decode and evaluate example ``index``; an evaluator exception is a result, not a crash."""
    layout = layout_decoder(spec.params, spec.options)(example_buffer(spec.seed, index))
    if layout is None:
        return ExampleResult(index, invalid=True)
    t0 = time.perf_counter()
    try:
        verdicts = spec.evaluator(spec.params, layout)
    except MemoryError:
        return ExampleResult(index, error=MEMORY_ERROR, seconds=time.perf_counter() - t0)
    except Exception:
        return ExampleResult(
            index, error=traceback.format_exc(limit=8)[-4000:], seconds=time.perf_counter() - t0
        )
    verdicts = tuple(verdicts)
    return ExampleResult(
        index,
        summarize(verdicts),
        seconds=time.perf_counter() - t0,
        outside=run_outside(spec.params, layout, verdicts),
    )


def run_batch(task: BatchTask) -> BatchResult:
    """Evaluate a batch in index order, stopping after its first failing example."""
    results = []
    for index in range(task.start, task.stop):
        result = evaluate_index(task.spec, index)
        results.append(result)
        if task.spec.is_failing(result):
            break
    return BatchResult(task.batch, tuple(results), f"pid {os.getpid()}")


class Executor(Protocol):
    """Runs batches somewhere; the campaign driver only sees this."""

    workers: int

    def submit(self, task: BatchTask) -> Any: ...

    def result(self, handle: Any) -> BatchResult:
        """The batch's result; raises :class:`WorkerDied` if its worker died."""
        ...

    def restart(self) -> bool:
        """Recover after :class:`WorkerDied`; True if every other pending handle is lost too."""
        ...

    def cancel(self, handles: list[Any]) -> None: ...

    def close(self) -> None: ...

    def describe(self) -> str: ...


class InlineExecutor:
    """Runs batches in this process when their result is asked for (tests, shrinking)."""

    workers = 1

    def submit(self, task: BatchTask) -> BatchTask:
        return task

    def result(self, handle: BatchTask) -> BatchResult:
        return run_batch(handle)

    def restart(self) -> bool:
        return False

    def cancel(self, handles: list[Any]) -> None:
        return None

    def close(self) -> None:
        return None

    def describe(self) -> str:
        return "in-process"


def limit_memory(megabytes: int | None) -> None:
    """Cap this process's address space (a worker initializer); ``None``: no cap."""
    if megabytes is None:
        return
    import resource

    _soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = megabytes * 1024 * 1024
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))


def _start_workers(pool: ProcessPoolExecutor, workers: int) -> None:
    """Start every worker now, with Ctrl-C ignored in them.

    Ctrl-C reaches the whole foreground process group: the driver handles it
    (exit status 130, closing the pool); a worker must not print its own
    KeyboardInterrupt traceback, even while it is still starting up. A
    process inherits an ignored SIGINT through spawn and Python keeps it
    ignored, so the workers are all spawned (one probe each, submitted while
    none is idle) inside this window.
    """
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if in_main else None
    try:
        probes = [pool.submit(os.getpid) for _ in range(workers)]
        for probe in probes:
            probe.result()
    finally:
        if in_main:
            signal.signal(signal.SIGINT, previous)


class LocalExecutor:
    """``jobs`` spawned worker processes (spawn, never fork: see the module doc).

    Each worker's address space is capped at ``memory_mb`` MiB (``None``: no
    cap), so a runaway simulation fails its example with MemoryError.
    """

    def __init__(self, jobs: int, memory_mb: int | None = WORKER_MEMORY_MB) -> None:
        if jobs < 1:
            raise InputError("--jobs", f"{jobs} worker processes", fix="use --jobs 1 or more")
        self.workers = jobs
        self.memory_mb = memory_mb
        # Compile the engine here, once, if the cache lacks it: spawned
        # workers then only load it instead of each compiling for seconds.
        from covproof.model import prepare_engine

        prepare_engine()
        self._pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=limit_memory,
            initargs=(self.memory_mb,),
        )
        # A worker that cannot even start (a script without the
        # ``if __name__ == "__main__":`` guard re-runs itself in every spawned
        # child) must not be mistaken for a layout that kills its worker.
        try:
            _start_workers(pool, self.workers)
        except BrokenProcessPool:
            pool.shutdown(wait=False, cancel_futures=True)
            raise WorkerStartError(
                "local worker processes die on start-up; if you call covproof from a script, "
                'put the call under `if __name__ == "__main__":` (workers are spawned and '
                "re-import the main module)"
            ) from None
        return pool

    def submit(self, task: BatchTask) -> Future[BatchResult]:
        return self._pool.submit(run_batch, task)

    def result(self, handle: Future[BatchResult]) -> BatchResult:
        try:
            return handle.result()
        except BrokenProcessPool as exc:
            raise WorkerDied(f"a local worker process died ({exc})") from exc

    def restart(self) -> bool:
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = self._new_pool()
        return True

    def cancel(self, handles: list[Future[BatchResult]]) -> None:
        for handle in handles:
            handle.cancel()

    def close(self) -> None:
        # Nothing still running is needed (the driver has what it reads), and a
        # simulation can take tens of seconds: stop the workers rather than wait.
        terminate = getattr(self._pool, "terminate_workers", None)  # Python >= 3.14
        if terminate is not None:
            terminate()
            self._pool.shutdown(wait=True)
            return
        # Take the processes first: shutdown() forgets them (sets _processes to
        # None), and a worker left running keeps the interpreter from exiting
        # until its simulation ends (Ctrl-C took 40 s to return).
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        for process in processes:
            process.join(timeout=10)

    def describe(self) -> str:
        return f"{self.workers} local worker process{'es' if self.workers > 1 else ''} (spawn)"


class DaskExecutor:
    """Batches on an existing Dask distributed cluster at ``address``."""

    def __init__(self, address: str, connect_timeout: float | None = None) -> None:
        if connect_timeout is None:
            connect_timeout = CONNECT_TIMEOUT
        try:
            from distributed import Client
        except ImportError:
            raise InputError(
                "--address",
                "the Dask distributed package is not installed",
                fix="pip install 'covproof[dask]', or drop --address to use local workers",
            ) from None
        try:
            self._client = Client(address, timeout=connect_timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(
                "--address",
                f"cannot reach a Dask scheduler at {address!r} within {connect_timeout:g} s ({type(exc).__name__}: {exc})",
                fix="start one with `dask scheduler` and `dask worker ADDRESS`, check the tcp://HOST:PORT, "
                "or drop --address to use local workers",
            ) from None
        self.address = address
        self.workers = max(
            sum(
                info.get("nthreads", 1)
                for info in self._client.scheduler_info()["workers"].values()
            ),
            1,
        )

    def submit(self, task: BatchTask) -> Any:
        return self._client.submit(run_batch, task, pure=False)

    def result(self, handle: Any) -> BatchResult:
        from distributed.scheduler import KilledWorker

        try:
            return handle.result()
        except KilledWorker as exc:
            raise WorkerDied(f"Dask workers died running this batch ({exc})") from exc

    def restart(self) -> bool:
        # The scheduler reschedules the other tasks of a dead worker itself.
        return False

    def cancel(self, handles: list[Any]) -> None:
        if handles:
            self._client.cancel(handles)

    def close(self) -> None:
        self._client.close()

    def describe(self) -> str:
        return f"Dask cluster at {self.address} ({self.workers} worker thread{'s' if self.workers > 1 else ''})"


def make_executor(
    jobs: int | None = None, address: str | None = None, memory_mb: int | None = WORKER_MEMORY_MB
) -> Executor:
    """The executor for ``--jobs`` / ``--address``: Dask if an address is given, else local workers.

    ``memory_mb`` caps each local worker (Dask workers have their own limits).
    """
    if address is not None:
        return DaskExecutor(address)
    if jobs is None:
        jobs = os.cpu_count() or 1
    return LocalExecutor(jobs, memory_mb)
