"""One interrupt mechanism for every command: signals set a flag, never raise.

A signal handler that raises lands wherever Python happens to be, which may be
inside a SNOPT callback or a compiled kernel (a crash, or a ``SystemError``).
:class:`InterruptFlag` only sets a flag; the work asks it between solver and
kernel calls.  Work that cannot be asked halfway (one long SNOPT program, e.g.
a collocation) runs in a child process that :func:`run_interruptible` ends at
once when the flag is set.
"""

from __future__ import annotations

import signal
import threading
import time

#: The signals that interrupt a command: Ctrl-C, ``kill``, and a closed terminal.
SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")
#: Seconds between two looks at the flag while a child process works.
POLL_S = 0.05


def install_handlers(handler) -> dict:
    """Set ``handler`` (a function, ``signal.SIG_IGN`` ...) for each of :data:`SIGNALS` this
    platform has, from the main thread only (elsewhere nothing changes); the handlers it
    replaced, by signal."""
    old = {}
    if threading.current_thread() is threading.main_thread():
        for name in SIGNALS:
            sig = getattr(signal, name, None)
            if sig is not None:
                old[sig] = signal.signal(sig, handler)
    return old


def ignore_signals_from_now() -> None:
    """Ignore the interrupting signals for the rest of the process: a command's answer is
    out, and the interpreter's shutdown (which puts Python's handlers back to the default,
    one that kills, but leaves ignored signals ignored) must not turn its exit code into a
    death by a signal."""
    install_handlers(signal.SIG_IGN)


class InterruptFlag:
    """Ctrl-C (SIGINT), SIGTERM and SIGHUP set a flag for the block's duration instead of
    raising.  Outside the main thread (e.g. a Dask worker) signals stay as they are."""

    def __init__(self):
        self.set = False
        self._old = {}

    def __call__(self) -> bool:
        return self.set

    def _handler(self, signum, frame):
        self.set = True

    def clear(self):
        """Forget an interrupt (the next one sets the flag again)."""
        self.set = False

    def __enter__(self):
        self._old = install_handlers(self._handler)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}
        return False


def end_with_parent():
    """Linux: SIGTERM this process when its parent dies (even by SIGKILL), no orphans."""
    import ctypes
    import sys
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - no prctl: the child ends on its own
        pass


def _child(fn, args, kwargs, queue):
    # the terminal's Ctrl-C reaches the whole process group: the parent decides
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    end_with_parent()
    try:
        queue.put(("ok", fn(*args, **kwargs)))
    except BaseException as exc:  # handed to the parent, which raises it
        queue.put(("error", exc))


def run_interruptible(fn, args=(), kwargs=None, stop=None):
    """``fn(*args, **kwargs)`` in a child process; None when ``stop()`` turned True first
    (the child is then ended at once).  ``fn`` and its arguments must pickle (a module-level
    function; arm names rather than models).  An exception of ``fn`` is raised here."""
    import multiprocessing
    import queue as queue_module
    ctx = multiprocessing.get_context("spawn")
    q = ctx.Queue()
    proc = ctx.Process(target=_child, args=(fn, args, kwargs or {}, q), daemon=True)
    proc.start()
    try:
        while True:
            if stop is not None and stop():
                return None
            try:
                kind, value = q.get(timeout=POLL_S)
            except queue_module.Empty:
                if not proc.is_alive():
                    # the child died without an answer (killed, or crashed in native code)
                    time.sleep(POLL_S)
                    try:
                        kind, value = q.get_nowait()
                    except queue_module.Empty:
                        raise RuntimeError(f"the child process ended with code "
                                           f"{proc.exitcode} before answering") from None
                else:
                    continue
            if kind == "error":
                raise value
            return value
    finally:
        if proc.is_alive():
            proc.terminate()
        proc.join(timeout=5)


__all__ = ["InterruptFlag", "SIGNALS", "end_with_parent", "run_interruptible"]
