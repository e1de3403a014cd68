"""Figures as PNG files: :func:`save_png` (drawn once) and :class:`PngWriter`, which saves a
batch of figures in this process and in a helper process side by side.

Drawing a figure is mostly Python (matplotlib's constrained layout and text) and holds the
GIL, so threads cannot draw two figures at once; a second process can.  The helper is
``python -m suspopt.plots.png``: it imports matplotlib only, reads ``(path, dpi, figure)``
pickles on its stdin (a :class:`~matplotlib.figure.Figure` pickles without its canvas; the
package's figures are built without pyplot and their formatters are module-level
functions), draws each with :func:`save_png` and answers on its stdout.  The helper takes
figures from the front of the queue and this process from the back, so neither waits for
the other.  The helper draws under this process's rcParams (sent when it starts); its
files are byte for byte those this process would write (tests/test_png_writer.py).

Nothing is lost to the helper: a figure it could not save (any exception, a helper that
died or could not start) is saved here, where the error, if it is the figure's or the
disk's, is raised as it would have been.  Warnings the helper's drawing raised are raised
again here.  :meth:`PngWriter.close` stops the helper and waits for it, so no file is
written after it returns.
"""

from __future__ import annotations

import collections
import os
import pickle
import subprocess
import sys
import threading
import warnings

__all__ = ["save_png", "PngWriter"]


def save_png(fig, path, dpi: int) -> None:
    """``fig`` as a PNG file at ``dpi``, drawn once.

    What ``savefig`` writes (matplotlib's Agg canvas, its PNG metadata), less its extra
    pass: with a layout engine ``savefig`` draws the figure twice (a pass without
    rendering, then the rendering pass, the constrained layout run in each); here one
    draw runs the layout and renders.  The figure keeps the Agg canvas.  zlib level 1: a
    third of the default's time for PNGs of flat colours (~10 % larger)."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.image import imsave

    canvas = FigureCanvasAgg(fig)
    fig.set_dpi(dpi)
    canvas.draw()
    imsave(path, canvas.buffer_rgba(), format="png", origin="upper", dpi=dpi,
           metadata={"Software": f"Matplotlib version{matplotlib.__version__}, "
                                 "https://matplotlib.org/"},
           pil_kwargs={"compress_level": 1})


def _rc_params() -> dict:
    """This process's rcParams, less those that choose a backend (the helper draws on Agg)."""
    import matplotlib

    return {k: v for k, v in matplotlib.rcParams.items() if not k.startswith("backend")}


def _start_helper():
    """The helper process (pipes to its stdin and stdout), or None when it cannot start."""
    # the helper imports what this process imports (a source checkout put on sys.path at
    # run time included): its module, and those the pickled figures name
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    try:
        proc = subprocess.Popen([sys.executable, "-m", "suspopt.plots.png"],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, env=env)
    except OSError:
        return None
    try:
        pickle.dump(_rc_params(), proc.stdin)
        proc.stdin.flush()
    except Exception:  # noqa: BLE001 - a helper that cannot start: this process saves all
        _stop(proc)
        return None
    return proc


def _stop(proc) -> None:
    """End the helper: EOF on its stdin, then a kill if it does not exit at once."""
    try:
        proc.stdin.close()
    except OSError:
        pass
    try:
        proc.wait(timeout=2.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    proc.stdout.close()


class PngWriter:
    """Save figures as PNG files here and in a helper process, each figure once.

    Use as a context manager: :meth:`submit` figures (the helper starts on them at once),
    do other work, then :meth:`close` (also on leaving the ``with``), which saves in this
    thread what the helper has not taken and returns when every file is written.  Leaving
    the ``with`` on an exception kills the helper and saves nothing more.

    Parameters
    ----------
    dpi : int
        Resolution of every file [dots per inch].
    helper : bool
        Start the helper process (False: every figure is saved in this process).
    done : callable, optional
        Called with each saved path, from this thread or the helper's feeder thread.
    """

    def __init__(self, dpi: int, helper: bool = True, done=None):
        self.dpi = int(dpi)
        self._done = done or (lambda path: None)
        self._jobs = collections.deque()
        self._ready = threading.Condition()
        self._closed = False
        self._returned = []          # jobs the helper could not save: saved here
        self._warned = []            # (category, message) of the helper's drawing
        self._proc = _start_helper() if helper else None
        self._feeder = None
        if self._proc is not None:
            self._feeder = threading.Thread(target=self._feed, name="suspopt-png", daemon=True)
            self._feeder.start()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self._shut(kill=True)
        return False

    def submit(self, fig, path) -> None:
        """Queue ``fig`` to be saved at ``path``."""
        with self._ready:
            if self._closed:
                raise RuntimeError("PngWriter.submit after close")
            self._jobs.append((fig, path))
            self._ready.notify()

    def _take(self, front: bool):
        """The next job from the front (the helper) or the back (this thread); None when
        none is left (the helper waits for one while the writer is open)."""
        with self._ready:
            while front and not self._jobs and not self._closed:
                self._ready.wait()
            if not self._jobs:
                return None
            return self._jobs.popleft() if front else self._jobs.pop()

    def _feed(self) -> None:
        """The feeder thread: hand the helper one job at a time; a job it could not save
        goes back to this process, and a helper that is gone takes no more."""
        while (job := self._take(front=True)) is not None:
            fig, path = job
            try:
                blob = pickle.dumps((str(path), self.dpi, fig), pickle.HIGHEST_PROTOCOL)
            except Exception:  # a figure that does not pickle is saved here
                self._returned.append(job)
                continue
            try:
                self._proc.stdin.write(blob)
                self._proc.stdin.flush()
                ok, warned = pickle.load(self._proc.stdout)
            except Exception:  # the helper is gone
                self._returned.append(job)
                return
            self._warned.extend(warned)
            if ok:
                self._done(path)
            else:
                self._returned.append(job)

    def close(self) -> None:
        """Save here what the helper has not taken; return when every figure is written."""
        with self._ready:
            self._closed = True
            self._ready.notify_all()
        try:
            while (job := self._take(front=False)) is not None:
                self._save(job)
            if self._feeder is not None:
                self._feeder.join()
            while self._returned:
                self._save(self._returned.pop(0))
            for category, message in self._warned:
                warnings.warn(message, category, stacklevel=2)
            self._warned = []
        except BaseException:
            self._shut(kill=True)
            raise
        self._shut(kill=False)

    def _save(self, job) -> None:
        fig, path = job
        save_png(fig, path, self.dpi)
        self._done(path)

    def _shut(self, kill: bool) -> None:
        """Stop the helper and wait for it: at once (``kill``), or after its last job."""
        with self._ready:
            self._jobs.clear()
            self._closed = True
            self._ready.notify_all()
        proc, self._proc = self._proc, None
        if proc is None:
            return
        if kill:
            proc.kill()          # the feeder's read or write fails at once
        if self._feeder is not None:
            self._feeder.join()
        _stop(proc)


def _helper_main() -> int:
    """The helper's loop: rcParams, then (path, dpi, figure) jobs until EOF."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent handles Ctrl-C and stops us
    import matplotlib

    matplotlib.use("Agg")
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    try:
        matplotlib.rcParams.update(pickle.load(stdin))
    except EOFError:
        return 0
    while True:
        try:
            path, dpi, fig = pickle.load(stdin)
        except EOFError:
            return 0
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                save_png(fig, path, dpi)
                ok = True
            except Exception:
                ok = False
        warned = [(w.category, str(w.message)) for w in caught]
        try:
            pickle.dump((ok, warned), stdout)
            stdout.flush()
        except (OSError, pickle.PicklingError):
            return 1


if __name__ == "__main__":
    sys.exit(_helper_main())
