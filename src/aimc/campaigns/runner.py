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
import logging
import math
import os
import signal
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field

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


def plan(spec: CampaignSpec, finished: dict[str, set[int]], chunk: int) -> list:
    """The chunks still to fly: (cell, landings) with at most ``chunk`` landings each, the
    landings of ``spec`` not in ``finished`` (cell label → indices), in cell then index order."""
    out = []
    for cell in spec.cells:
        done = finished.get(cell.label, set())
        missing = [i for i in range(spec.landings) if i not in done]
        out.extend((cell, missing[k: k + chunk]) for k in range(0, len(missing), chunk))
    return out


def _single_threaded() -> int:
    """Run on each worker: numba's threads to one (cores are the workers'), the pid back."""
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
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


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
    with store.locked():
        store.prepare(spec)
        todo = plan(spec, store.finished(), chunk)
        wanted = spec.landings * len(spec.cells)
        summary = RunSummary(wanted=wanted, already=wanted - sum(len(p) for _, p in todo))
        t0 = time.perf_counter()
        if todo:
            with _sigterm_as_interrupt(), _dask_client(scheduler, workers, client) as c:
                _run_chunks(c, spec, store, todo, summary, quiet, stream, t0)
        summary.seconds = time.perf_counter() - t0
        store.clear_failures(store.finished())
    return summary


def _run_chunks(c, spec, store, todo, summary, quiet, stream, t0: float) -> None:
    from distributed import as_completed

    try:
        c.run(_worker_check)
    except (ImportError, ModuleNotFoundError) as exc:
        raise ValueError(f"the Dask workers cannot import aimc ({exc}); install aimc on every "
                         f"worker") from None
    pids = c.run(_single_threaded)
    summary.workers = len(pids)
    summary.startup = time.perf_counter() - t0
    window = max(2, IN_FLIGHT * max(1, len(pids)))
    progress = _Progress(summary.wanted, summary.already, quiet, stream)
    pending = iter(todo)
    running = {}

    def submit() -> bool:
        item = next(pending, None)
        if item is None:
            return False
        cell, landings = item
        fut = c.submit(fly_chunk, spec, cell, landings, retries=1, pure=False)
        running[fut] = item
        return True

    queue = as_completed()
    try:
        for _ in range(window):
            if not submit():
                break
            queue.add(next(reversed(running)))
        for fut in queue:
            cell, landings = running.pop(fut)
            try:
                table = fut.result()
            except Exception as exc:  # a chunk that raised twice, or whose worker kept dying
                text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
                seeds = landing_seeds(spec.seed, cell, landings)
                store.write_failure(cell, landings, seeds, text, attempts=2)
                summary.failed += len(landings)
                summary.failures.append((cell.label, list(landings), text))
            else:
                store.write_chunk(cell, table)
                summary.flown += len(landings)
                progress.update(len(landings))
            fut.release()
            if submit():
                queue.add(next(reversed(running)))
    except KeyboardInterrupt:
        for fut in running:
            fut.cancel()
        raise
    finally:
        progress.close()
