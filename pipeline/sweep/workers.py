"""Where a sweep's tasks run: in this process, in local worker processes, or on a Dask cluster.

A task is one pair (:func:`pipeline.sweep.pair.run_pair`); :func:`execute` yields each task's rows as
it completes. Local workers are started by ``spawn`` (the same on every platform), one task each at
a time, so that a worker that dies names its task exactly; each ends with the sweep's process (even
when it is killed) and leaves Ctrl-C to it. On Dask (``scheduler="tcp://host:port"``, the optional
``dask`` extra), a worker that dies fails its task's rows, and the scheduler's retries run again
the tasks that were only waiting on it.
"""

import os
import signal
import time

from .. import signals
from ..errors import InputError, one_line
from .pair import failure_rows, run_pair

__all__ = ["execute", "CONNECT_TIMEOUT"]

#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT = 10
#: The signals that stop a sweep: the main process's alone (its workers ignore them).
STOP_SIGNALS = set(signals.STOP)


def _task(task):
    """Run one task: (source, target, methods, options, sheet)."""
    source, target, methods, options, sheet = task
    return run_pair(source, target, methods, options, sheet=sheet)


def execute(tasks, *, workers, scheduler):
    """Yield each task's rows as it completes: here, in local worker processes, or on a Dask cluster."""
    if not tasks:
        return
    if scheduler is not None:
        yield from _on_dask(tasks, scheduler)
        return
    workers = workers or os.cpu_count() or 1
    if workers == 1 or len(tasks) == 1:
        for task in tasks:
            yield _task(task)
        return
    yield from _WorkerPool(min(workers, len(tasks))).run(tasks)


def _on_dask(tasks, scheduler):
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise InputError("--scheduler needs Dask distributed: pip install -e '.[dask]'") from None
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except Exception as exc:  # noqa: BLE001 - bad addresses raise ValueError, TypeError, OSError, TimeoutError...
        raise InputError(f"{scheduler}: cannot reach the Dask scheduler ({one_line(exc)})") from None
    try:
        futures = client.map(_task, tasks, pure=False)
        which = {f.key: task for f, task in zip(futures, tasks)}
        for fut in dask_completed(futures):
            try:
                yield fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker and the like: the task's rows say so
                yield failure_rows(which[fut.key], f"the Dask worker failed on this pair ({type(exc).__name__}: {one_line(exc)})")
    finally:
        client.close()


def _worker_start():
    """In a new worker: end when the parent ends, and leave Ctrl-C and SIGTERM to the parent.

    The worker was started with both blocked (:meth:`_WorkerPool._start`), so that a Ctrl-C to the
    whole process group while it starts neither prints a traceback nor kills it: both are ignored
    before they are unblocked. The parent stops its workers itself."""
    import threading

    for s in STOP_SIGNALS:
        signal.signal(s, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
    from ..cli import tune_allocator

    tune_allocator()  # as the command's process has it
    try:  # Linux: the kernel kills this worker when the sweep's process dies, even by SIGKILL
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    parent = os.getppid()

    def watch():  # everywhere else: notice that the parent is gone
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _worker_loop(conn):
    """A worker process: run the tasks sent over ``conn`` one at a time, send back their rows."""
    _worker_start()
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        try:
            rows = _task(task)
        except Exception as exc:  # noqa: BLE001 - a bug in one task is that task's rows, not the sweep's end
            rows = failure_rows(task, f"error: {type(exc).__name__}: {one_line(exc)}")
        conn.send(rows)


class _WorkerPool:
    """``count`` worker processes, one task each at a time, so a worker that dies names its task exactly."""

    def __init__(self, count):
        import multiprocessing
        from multiprocessing import resource_tracker

        self.ctx = multiprocessing.get_context("spawn")
        self.count = count
        self.busy = {}  # process -> (connection, task)
        self.started = []  # every worker process, stopped when the pool ends
        # spawn starts multiprocessing's resource tracker with the first process, and unblocks SIGINT and
        # SIGTERM after starting it: started now, it cannot unblock them while a worker is being started
        resource_tracker.ensure_running()

    def _start(self):
        here, there = self.ctx.Pipe()
        proc = self.ctx.Process(target=_worker_loop, args=(there,), daemon=True)
        # the worker starts with the stop signals blocked (it inherits the mask), and this process is not
        # stopped half way through starting it (a worker left without its task prints a traceback)
        with signals.deferred():
            blocked = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
            try:
                proc.start()
                self.started.append(proc)
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        there.close()
        return proc, here

    def run(self, tasks):
        from multiprocessing.connection import wait

        pending, idle = list(reversed(tasks)), []
        try:
            idle = [self._start() for _ in range(self.count)]
            while pending or self.busy:
                while idle and pending:
                    proc, conn = idle.pop()
                    task = pending.pop()
                    conn.send(task)
                    self.busy[proc] = (conn, task)
                ready = wait([c for c, _ in self.busy.values()] + [p.sentinel for p in self.busy])
                for proc, (conn, task) in list(self.busy.items()):
                    if conn in ready and conn.poll():
                        try:
                            rows = conn.recv()
                        except EOFError:
                            continue  # died while answering: its sentinel says so below
                        del self.busy[proc]
                        idle.append((proc, conn))
                        yield rows
                    elif proc.sentinel in ready and not proc.is_alive():
                        del self.busy[proc]
                        conn.close()
                        code = proc.exitcode
                        how = f"killed by signal {-code}" if code is not None and code < 0 else f"exit status {code}"
                        yield failure_rows(task, f"the worker process died on this pair ({how}: killed, or out of memory)")
                        if pending:
                            idle.append(self._start())
            for _, conn in idle:
                conn.send(None)
        finally:
            self._stop()

    def _stop(self):
        for proc in self.started:
            if proc.is_alive():
                proc.kill()
        for proc in self.started:
            proc.join(timeout=5)
