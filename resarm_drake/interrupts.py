"""One interrupt mechanism for every command: signals set a flag, never raise.

A signal handler that raises lands wherever Python happens to be, which may be
inside a SNOPT callback or a compiled kernel (a crash, or a ``SystemError``).
``InterruptFlag`` only sets a flag; the work asks it between solver and
kernel calls.  Work that cannot be asked halfway (one long SNOPT program, e.g.
a collocation) runs in a child process that ``run_interruptible`` ends at
once when the flag is set.
"""

from __future__ import annotations

import signal
import threading

#: The signals that interrupt a command: Ctrl-C, ``kill``, and a closed terminal.
SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")
#: Seconds between two looks at the flag while a child process works.
POLL_S = 0.05


def install_handlers(handler) -> dict:
    """Set ``handler`` (a function, ``signal.SIG_IGN`` ...) for each of ``SIGNALS`` this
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


def module_command(module: str) -> tuple:
    """The command line and environment that run ``python -m module`` of this package in a
    child: the child imports the copy of ``resarm_drake`` that this process imported (its
    folder first on ``PYTHONPATH``), not whichever copy its working folder or
    ``sys.path`` would find first (a source checkout beside an installed package): the
    same code, and the same compiled kernels in its cache."""
    import os
    import sys
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([root] + [p for p in env.get("PYTHONPATH", "").split(
        os.pathsep) if p and p != root])
    return [sys.executable, "-P", "-m", module], env  # -P: not the working folder first


def run_interruptible(fn, args=(), kwargs=None, stop=None):
    """``fn(*args, **kwargs)`` in a child process; None when ``stop()`` turned True before
    the answer came (the child is then ended at once).  ``fn`` and its arguments must
    pickle (a module-level function; arm names rather than models).  An exception of
    ``fn`` is raised here.

    The child (``resarm_drake.child_worker``) is a process of its own in a session of
    its own: a signal to the command's process group (``timeout``, a closed terminal, a job
    manager) reaches this process alone, which decides, and multiprocessing's spawn and its
    resource tracker (which such a signal kills, with tracebacks) are not involved.  Many
    calls: ``ChildWorker`` keeps one child for all."""
    with ChildWorker() as worker:
        return worker.call(fn, args, kwargs, stop)


class ChildWorker:
    """A child process for many calls (``run_interruptible``'s, kept): one process (its
    imports and compiled kernels loaded once) answers call after call; ``call`` returns None when
    ``stop()`` turned True first, and the child is then ended at once (the next call
    starts another).  Started at construction, so that its imports overlap the caller's
    work; ``close()`` (or the ``with`` block's end) ends it.  ``warm_up``: ``"module:function"``
    that the child calls before it waits for its first call (to load the compiled kernels
    that the calls will use while the caller still imports its own)."""

    def __init__(self, warm_up: str | None = None):
        self._proc = None
        self._warm_up = warm_up
        self._start()

    def _start(self):
        import subprocess
        cmd, env = module_command("resarm_drake.child_worker")
        self._proc = subprocess.Popen(cmd + ([self._warm_up] if self._warm_up else []), env=env,
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                      start_new_session=True)

    def call(self, fn, args=(), kwargs=None, stop=None):
        """``fn(*args, **kwargs)`` in the child (see ``run_interruptible``)."""
        import pickle
        if self._proc is None or self._proc.poll() is not None:
            self._end()
            self._start()
        proc, box = self._proc, {}
        payload = pickle.dumps((fn, tuple(args), dict(kwargs or {})))

        def exchange():
            try:
                proc.stdin.write(len(payload).to_bytes(8, "little") + payload)
                proc.stdin.flush()
                size = int.from_bytes(_read_exactly(proc.stdout, 8), "little")
                box["answer"] = _read_exactly(proc.stdout, size)
            except (OSError, ValueError, EOFError):  # ended by _end, or the child died
                pass

        talk = threading.Thread(target=exchange, daemon=True)
        talk.start()
        while talk.is_alive():
            if stop is not None and stop():
                self._end()
                return None
            talk.join(POLL_S)
        try:
            kind, value = pickle.loads(box["answer"])
        except Exception:  # noqa: BLE001 - no answer, or a torn one
            code = proc.poll()
            self._end()
            if stop is not None and stop():
                return None
            raise RuntimeError(f"the child process ended with code {code} before "
                               "answering") from None
        if kind == "error":
            raise value
        return value

    def _end(self):
        proc, self._proc = self._proc, None
        if proc is None:
            return
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        for stream in (proc.stdin, proc.stdout):
            try:
                stream.close()
            except (OSError, ValueError):
                pass

    def close(self):
        self._end()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


#: Largest call or answer a frame may announce [bytes]: a larger length is not a frame
#: (stray bytes on the stream), and is refused before any memory is taken for it.
MAX_FRAME = 1 << 28


def _read_exactly(stream, size: int) -> bytes:
    if not 0 <= size <= MAX_FRAME:
        raise EOFError(f"not a frame: a length of {size} bytes")
    data = b""
    while len(data) < size:
        chunk = stream.read(size - len(data))
        if not chunk:
            raise EOFError("the child's answer ended early")
        data += chunk
    return data


def _child_setup():
    """The child's signals (the parent decides) and streams: returns the stream its answers
    go to (what was stdout); what its calls print (SNOPT writes to descriptor 1) goes to
    stderr."""
    import os
    import sys
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)
    end_with_parent()
    answer = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    return answer


def _answer_of(request: bytes) -> bytes:
    """The pickled ``("ok", value)`` or ``("error", exception)`` of one pickled call."""
    import pickle
    try:
        fn, args, kwargs = pickle.loads(request)
        out = ("ok", fn(*args, **kwargs))
    except BaseException as exc:  # handed to the parent, which raises it
        out = ("error", exc)
    try:
        return pickle.dumps(out)
    except Exception as exc:  # noqa: BLE001
        return pickle.dumps(("error", RuntimeError(f"the child's answer does not pickle: "
                                                   f"{exc}")))


def child_main() -> int:
    """The child of a ``ChildWorker``: its warm-up (``"module:function"``, the first
    argument, if any), then calls on stdin and their pickled answers (``("ok", value)`` or
    ``("error", exception)``) on what was stdout, each framed by its length (8 bytes,
    little-endian), until stdin ends."""
    import sys
    answer = _child_setup()
    if len(sys.argv) > 1:  # the warm-up: what fails here fails again in the call, and says so
        import importlib
        module, _, function = sys.argv[1].partition(":")
        try:
            getattr(importlib.import_module(module), function)()
        except Exception:  # noqa: BLE001
            pass
    while True:
        try:
            size = int.from_bytes(_read_exactly(sys.stdin.buffer, 8), "little")
            request = _read_exactly(sys.stdin.buffer, size)
        except EOFError:  # the parent is done
            return 0
        data = _answer_of(request)
        answer.write(len(data).to_bytes(8, "little") + data)
        answer.flush()


__all__ = ["ChildWorker", "InterruptFlag", "SIGNALS", "child_main", "end_with_parent",
           "run_interruptible"]
