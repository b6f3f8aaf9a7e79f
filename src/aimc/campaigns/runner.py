"""Running a campaign on Dask: chunks of landings out to workers, finished chunks to disk.

By default a :class:`distributed.LocalCluster` with one single-threaded worker process per core;
``scheduler="tcp://host:8786"`` attaches to a running cluster instead (started with
``dask scheduler`` and ``dask worker tcp://host:8786``; every worker needs aimc installed, and
the results come back to this process, which alone writes the directory, so the workers need no
shared disk). A run skips the landings already finished in the directory, whatever the chunk
size, so an interrupted campaign resumes where it stopped: Ctrl-C or SIGTERM stop it with every
finished chunk kept. A chunk that raises is retried once, then recorded as failed with its
error and seeds (:mod:`aimc.campaigns.store`) and the rest goes on. A worker that dies has its
chunks flown again elsewhere (Dask's own rescheduling).

At most a few chunks per worker are in flight at a time, so a campaign of millions of landings
holds only a window of them in memory.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import math
import os
import signal
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field

import numpy as np

from .. import _checks
from .chunk import MAX_CHUNK, fly_chunk
from .seeds import landing_seeds
from .spec import CampaignSpec
from .store import CampaignDir

#: Landings per chunk by default: some seconds of work. The batch path pays a fixed Python cost
#: per control period whatever the batch (about 0.5 ms), so chunks of 100 run at about half the
#: rate of chunks of 1,000 (docs/benchmarks.md); 500 keeps most of the rate and loses little
#: to an interruption.
DEFAULT_CHUNK = 500
#: Chunks in flight per worker.
IN_FLIGHT = 3
#: How long a run waits for a cluster without workers to get one (s).
WORKER_WAIT = 60.0
_NONE = np.zeros(0, dtype=np.int64)


class ClusterLost(RuntimeError):
    """The Dask scheduler went away during a run (the finished chunks are kept)."""


@dataclass
class RunSummary:
    """What a run did: landings wanted, already finished before it, flown by it and failed in
    it, the chunks that failed (cell label, landings, error), the wall time (s), of which
    ``startup`` (s) went to starting or reaching the cluster, and the workers."""

    wanted: int
    already: int
    flown: int = 0
    failed: int = 0
    failures: list = field(default_factory=list)
    seconds: float = 0.0
    startup: float = 0.0
    workers: int = 0

    @property
    def rate(self) -> float:
        """Landings flown per second of wall time."""
        return self.flown / self.seconds if self.seconds > 0 else math.nan

    @property
    def working_rate(self) -> float:
        """Landings flown per second once the cluster was up."""
        busy = self.seconds - self.startup
        return self.flown / busy if busy > 0 else math.nan


def missing(spec: CampaignSpec, finished: dict[str, np.ndarray]) -> int:
    """How many landings of ``spec`` are not in ``finished`` (:meth:`CampaignDir.finished`)."""
    return sum(spec.landings - int(np.count_nonzero(finished.get(c.label, _NONE) < spec.landings))
               for c in spec.cells)


def plan(spec: CampaignSpec, finished: dict[str, np.ndarray], chunk: int):
    """The chunks still to fly, one by one: (cell, landings) with at most ``chunk`` landings
    each, the landings of ``spec`` not in ``finished`` (cell label → sorted indices), in cell
    then index order. Memory goes with the finished landings, not with the campaign's size."""
    for cell in spec.cells:
        done = finished.get(cell.label, _NONE)
        edges = np.concatenate([[-1], done[done < spec.landings], [spec.landings]])
        part: list[int] = []
        for a, b in itertools.pairwise(edges):
            i = int(a) + 1
            while i < b:
                take = min(int(b) - i, chunk - len(part))
                part.extend(range(i, i + take))
                i += take
                if len(part) == chunk:
                    yield cell, part
                    part = []
        if part:
            yield cell, part


def _single_threaded() -> int:
    """Run on each worker: numba's threads to one (cores are the workers') in the thread this
    runs in, the pid back (numba's count is per thread: each chunk sets its own,
    :func:`~aimc.campaigns.chunk.fly_chunk`)."""
    import numba

    numba.set_num_threads(1)
    return os.getpid()


def _worker_check() -> str:
    import aimc

    return aimc.__version__


class _Progress:
    """A tqdm bar on a terminal, else a line at every 10 %; nothing when quiet."""

    def __init__(self, total: int, initial: int, quiet: bool, stream):
        self.total, self.done, self.stream, self.quiet = total, initial, stream, quiet
        self.start, self.initial = time.perf_counter(), initial
        self.bar = None
        self.next_tenth = math.floor(10 * initial / total) + 1 if total else 11
        if not quiet and stream.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, unit="landing", file=stream,
                            smoothing=0.1, dynamic_ncols=True)

    def update(self, n: int) -> None:
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
            return
        if self.quiet or not self.total:
            return
        tenth = min(10, math.floor(10 * self.done / self.total))
        if tenth < self.next_tenth:
            return
        self.next_tenth = tenth + 1
        elapsed = time.perf_counter() - self.start
        rate = (self.done - self.initial) / elapsed if elapsed > 0 else math.nan
        left = (self.total - self.done) / rate if rate > 0 else math.nan
        print(f"{10 * tenth:3d} % {self.done}/{self.total} landings, {rate:.1f} landings/s, "
              f"ETA {left:.0f} s", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


@contextlib.contextmanager
def _dask_client(scheduler, workers, client):
    """The Client to use: ``client`` as given, one attached to ``scheduler``, or a new
    LocalCluster of ``workers`` single-threaded processes (default: one per core)."""
    if client is not None:
        yield client
        return
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            c = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ValueError(f"--scheduler: cannot reach a Dask scheduler at {scheduler!r}: "
                             f"{exc}") from None
        try:
            yield c
        finally:
            c.close()
        return
    n = workers or _cores()
    # the workers ignore SIGINT: Ctrl-C on a terminal reaches the whole process group, and
    # this process, not they, is to stop the run; a SIGTERM while the cluster starts is held
    # until it has started, so that it is closed rather than left half built
    held = []
    restore = _hold_signals(held)
    try:
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
    finally:
        restore()
    if held:
        cluster.close()
        raise KeyboardInterrupt
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def _cores() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on every platform
        return os.cpu_count() or 1


def _hold_signals(held: list):
    """Ignore SIGINT and note a SIGTERM in ``held`` (main thread only); returns a function
    that restores both handlers."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    old_int = signal.signal(signal.SIGINT, signal.SIG_IGN)
    old_term = signal.signal(signal.SIGTERM, lambda signum, frame: held.append(signum))

    def restore():
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)

    return restore


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises KeyboardInterrupt, as Ctrl-C does, while the run is on (main thread)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def run_campaign(spec: CampaignSpec, out, *, scheduler: str | None = None,
                 workers: int | None = None, chunk: int = DEFAULT_CHUNK, quiet: bool = False,
                 client=None, stream=None) -> RunSummary:
    """Fly the landings of ``spec`` not yet finished in the directory ``out``.

    Parameters
    ----------
    spec : CampaignSpec
        From :func:`~aimc.campaigns.load_spec`.
    out : path
        The campaign directory (created; :mod:`aimc.campaigns.store`).
    scheduler : str, optional
        Address of a running Dask scheduler, e.g. ``"tcp://host:8786"``.
    workers : int, optional
        Worker processes of the local cluster (default: one per core); not with
        ``scheduler`` or ``client``.
    chunk : int
        Landings per chunk, 1 to :data:`~aimc.campaigns.chunk.MAX_CHUNK`.
    quiet : bool
        No progress output.
    client : distributed.Client, optional
        An existing client to run on.
    stream : file, optional
        Where progress goes (default ``sys.stderr``).

    Raises
    ------
    ValueError
        For a directory that holds another campaign or that another run is using, a bad
        ``chunk`` or ``workers``, or a scheduler that cannot be reached or whose workers lack
        aimc.
    KeyboardInterrupt
        On Ctrl-C or SIGTERM, after the finished chunks are on disk.
    """
    if not isinstance(spec, CampaignSpec):
        raise TypeError(f"spec must be a CampaignSpec (aimc.campaigns.load_spec); got "
                        f"{type(spec).__name__}")
    chunk = _checks.integer("chunk", chunk, minimum=1)
    if chunk > MAX_CHUNK:
        raise ValueError(f"chunk must be an integer in [1, {MAX_CHUNK}]; got {chunk}")
    if workers is not None:
        workers = _checks.integer("workers", workers, minimum=1)
        if scheduler is not None or client is not None:
            raise ValueError("workers: only for the local cluster, not with scheduler or "
                             "client (the cluster has its own workers)")
    quiet = _checks.boolean("quiet", quiet)
    stream = sys.stderr if stream is None else stream
    store = CampaignDir(out)
    with _sigterm_as_interrupt(), store.locked():
        store.check(spec)
        finished = store.finished()
        wanted = spec.landings * len(spec.cells)
        todo = missing(spec, finished)
        summary = RunSummary(wanted=wanted, already=wanted - todo)
        t0 = time.perf_counter()
        if todo:
            with _dask_client(scheduler, workers, client) as c:
                _check_workers(c, summary, quiet, stream)
                summary.startup = time.perf_counter() - t0
                store.start(spec)
                _run_chunks(c, spec, store, plan(spec, finished, chunk), summary, quiet, stream)
        else:
            store.start(spec)
        summary.seconds = time.perf_counter() - t0
        store.clear_failures(store.finished())
    return summary


def _check_workers(c, summary: RunSummary, quiet: bool, stream) -> None:
    """The cluster has workers (waiting up to :data:`WORKER_WAIT` for one), each with this
    version of aimc; numba's threads to one on each."""
    import aimc

    if not c.scheduler_info().get("workers"):
        if not quiet:
            print(f"waiting for Dask workers at {c.scheduler.address} ...", file=stream,
                  flush=True)
        try:
            c.wait_for_workers(1, timeout=WORKER_WAIT)
        except TimeoutError:
            raise ValueError(f"the Dask scheduler at {c.scheduler.address} has no workers "
                             f"after {WORKER_WAIT:g} s; start some (dask worker ADDRESS)"
                             ) from None
    try:
        versions = c.run(_worker_check)
    except Exception as exc:  # a worker that cannot unpickle aimc's function raises a plain one
        if "No module named" in str(exc) or isinstance(exc, ImportError):
            raise ValueError(f"the Dask workers cannot import aimc ({exc}); install aimc on "
                             f"every worker") from None
        raise
    other = {w: v for w, v in versions.items() if v != aimc.__version__}
    if other:
        w, v = next(iter(other.items()))
        raise ValueError(f"the Dask worker {w} has aimc {v}, this process {aimc.__version__}; "
                         f"every worker needs the same version ({len(other)} differ)")
    summary.workers = len(c.run(_single_threaded))


def _run_chunks(c, spec, store, todo, summary, quiet, stream) -> None:
    import dask
    from distributed import KilledWorker, as_completed
    from distributed.client import CancelledError, ClosedClientError
    from distributed.comm.core import CommClosedError

    window = max(2, IN_FLIGHT * max(1, summary.workers))
    progress = _Progress(summary.wanted, summary.already, quiet, stream)
    pending = iter(todo)
    running = {}

    def submit() -> bool:
        item = next(pending, None)
        if item is None:
            return False
        cell, landings = item
        try:
            fut = c.submit(fly_chunk, spec, cell, landings, retries=1, pure=False)
        except ClosedClientError as exc:
            raise ClusterLost(f"lost the Dask cluster ({exc})") from None
        running[fut] = item
        queue.add(fut)
        return True

    queue = as_completed()
    try:
        for _ in range(window):
            if not submit():
                break
        for fut in queue:
            cell, landings = running.pop(fut)
            try:
                table = fut.result()
            except (CancelledError, ClosedClientError, CommClosedError) as exc:  # cluster gone
                raise ClusterLost(f"lost the Dask cluster while a chunk of {cell.label} was "
                                  f"flying ({type(exc).__name__}: {exc})") from None
            except Exception as exc:  # a chunk that raised twice, or whose worker kept dying
                text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
                attempts = (dask.config.get("distributed.scheduler.allowed-failures") + 1
                            if isinstance(exc, KilledWorker) else 2)
                seeds = landing_seeds(spec.seed, cell, landings)
                store.write_failure(cell, landings, seeds, text, attempts=attempts)
                summary.failed += len(landings)
                summary.failures.append((cell.label, list(landings), text))
            else:
                store.write_chunk(cell, table)
                summary.flown += len(landings)
                progress.update(len(landings))
            fut.release()
            submit()
    except KeyboardInterrupt:
        for fut in running:
            fut.cancel()
        raise
    finally:
        progress.close()
