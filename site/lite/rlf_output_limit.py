"""Output that cannot freeze the page: coalesce the kernel's stdout/stderr and cap each cell's text.

pyodide-kernel 0.6.1 sends one message to the page for every ``write`` (``print(i)`` is two),
and JupyterLab re-renders a cell's whole stream text for each one, so ``while True: print(i)``
kept the page busy for minutes (Stop could not be clicked) and 5000 prints took ~13 s.
This module, run in the kernel right after ``import pyodide_kernel`` (tools/kernel_prewarm.py
puts it into the worker), changes how the kernel's two streams send, as Colab and JupyterLab's
output limits do:

* **Coalesce.** Up to ``BURST`` writes go out at once (a cell's few prints look as before);
  beyond that, text waits and goes out in one message at most ``RATE`` times a second.
  Waiting text is sent before anything else the cell shows (a display, a widget message, the
  cell's result) and when the cell ends, so the order of outputs stays the same. Python runs
  synchronously in the worker, so there is no timer: text printed just before a long silent
  computation can wait until the next write, flush, output or the cell's end.
* **Cap.** A cell keeps the first ``HEAD_LINES`` lines (or ``HEAD_CHARS`` characters) of each
  stream; past that, the rest is counted, not sent, and one note below says how much was left
  out and shows the last ``TAIL_LINES`` lines (updated at most every ``NOTE_EVERY`` s).

Pure logic in ``OutputLimiter`` (tested in CPython, tests/py/test_output_limit.py); ``install``
wires it into pyodide_kernel.
"""

from __future__ import annotations

import time
from collections import deque

HEAD_LINES = 2000
HEAD_CHARS = 100_000
TAIL_LINES = 20
BURST = 20  # messages that may go out back to back
RATE = 20.0  # messages a second once the burst is spent
NOTE_EVERY = 0.5  # seconds between updates of the "output truncated" note


class _StreamState:
    def __init__(self, stream):
        self.stream = stream
        self.pending: list[str] = []
        self.lines = 0
        self.chars = 0
        self.dropped_lines = 0
        self.dropped_chars = 0
        self.tail: deque[str] = deque(maxlen=TAIL_LINES)
        self.partial = ""
        self.note = None  # the handle of the shown note
        self.note_time = -1e9


def note_text(name: str, dropped_lines: int, dropped_chars: int, tail: list[str], *, final: bool) -> str:
    """What the "output truncated" note says."""
    what = "error output" if name == "stderr" else "output"
    head = (f"[{what} truncated: {dropped_lines:,} more line{'s' if dropped_lines != 1 else ''} "
            f"({dropped_chars:,} characters) not shown; a cell shows its first {HEAD_LINES:,} lines]")
    if not final:
        head += " (still running)"
    if tail:
        head += f"\nThe last {len(tail)} line{'s' if len(tail) != 1 else ''}:\n" + "\n".join(tail)
    return head


class OutputLimiter:
    """Coalesces and caps the writes of named streams.

    Args:
        send: ``send(stream, text)`` delivers text now (the kernel's stream callback).
        show_note: ``show_note(state, text, final)`` shows or updates the truncation note.
        clock: seconds, monotonic.
    """

    def __init__(self, send, show_note=None, clock=time.monotonic):
        self.send = send
        self.show_note = show_note
        self.clock = clock
        self.tokens = float(BURST)
        self.last = clock()
        self.states: dict[int, _StreamState] = {}
        self.sent_messages = 0
        self.in_cell = False

    def _state(self, stream) -> _StreamState:
        s = self.states.get(id(stream))
        if s is None:
            s = self.states[id(stream)] = _StreamState(stream)
        return s

    def _token(self) -> bool:
        now = self.clock()
        self.tokens = min(float(BURST), self.tokens + (now - self.last) * RATE)
        self.last = now
        if self.tokens >= 1:
            self.tokens -= 1
            return True
        return False

    def _send(self, s: _StreamState) -> None:
        if s.pending:
            text = "".join(s.pending)
            s.pending.clear()
            self.sent_messages += 1
            self.send(s.stream, text)

    def write(self, stream, text) -> int:
        text = str(text)
        s = self._state(stream)
        if not s.dropped_chars:
            cut = min(len(text), HEAD_CHARS - s.chars)
            room_lines = HEAD_LINES - s.lines
            if room_lines <= 0:
                cut = 0
            else:  # stop after the room_lines-th newline
                pos = -1
                for _ in range(room_lines):
                    pos = text.find("\n", pos + 1, cut)
                    if pos < 0:
                        break
                else:
                    cut = pos + 1
            kept, rest = text[:cut], text[cut:]
            if kept:
                s.pending.append(kept)
                s.lines += kept.count("\n")
                s.chars += len(kept)
        else:
            rest = text
        if rest:
            self._drop(s, rest)
        if s.pending and self._token():
            self._send(s)
        if s.dropped_chars and self.clock() - s.note_time >= NOTE_EVERY:
            self._note(s, final=False)
        return len(text)

    def _drop(self, s: _StreamState, rest: str) -> None:
        s.dropped_chars += len(rest)
        s.dropped_lines += rest.count("\n")
        parts = (s.partial + rest).split("\n")
        s.partial = parts.pop()[-1000:]
        s.tail.extend(p[-1000:] for p in parts[-TAIL_LINES:])

    def _note(self, s: _StreamState, *, final: bool) -> None:
        self.flush_all()
        s.note_time = self.clock()
        tail = list(s.tail) + ([s.partial] if s.partial else [])
        lines = s.dropped_lines + (1 if s.partial else 0)
        if self.show_note:
            self.show_note(s, note_text(getattr(s.stream, "name", "stdout"), lines, s.dropped_chars,
                                        tail[-TAIL_LINES:], final=final), final)

    def flush(self, stream) -> None:
        """A flush asked for by the program (print(..., flush=True)): sent when the rate allows."""
        s = self._state(stream)
        if s.pending and self._token():
            self._send(s)

    def flush_all(self) -> None:
        """Send every waiting text now (before another output, and when a cell ends)."""
        for s in list(self.states.values()):
            self._send(s)

    def end_cell(self) -> None:
        """The cell is over: send what waits, finish the notes, start counting afresh."""
        self.flush_all()
        for s in list(self.states.values()):
            if s.dropped_chars:
                self._note(s, final=True)
        self.states.clear()


def install():
    """Wire an OutputLimiter into pyodide_kernel's streams, display publisher, comms and shell."""
    import pyodide_kernel
    from IPython.display import display
    from pyodide_kernel import comm as lite_comm
    from pyodide_kernel.display import LiteDisplayHook, LiteDisplayPublisher, LiteStream

    def send(stream, text):
        callback = stream.publish_stream_callback
        if callback:
            callback(stream.name, text)

    def show_note(state, text, final):
        bundle = {"text/plain": text}
        if state.note is None:
            state.note = display(bundle, raw=True, display_id=True)
        else:
            state.note.update(bundle, raw=True)

    limiter = OutputLimiter(send, show_note)

    def write(self, text):
        return limiter.write(self, text)

    def flush(self):
        limiter.flush(self)

    LiteStream.write = write
    LiteStream.flush = flush

    def flushing_first(method):
        def wrapper(*args, **kwargs):
            limiter.flush_all()
            return method(*args, **kwargs)
        wrapper.__name__ = method.__name__
        wrapper.__doc__ = method.__doc__
        return wrapper

    LiteDisplayPublisher.publish = flushing_first(LiteDisplayPublisher.publish)
    LiteDisplayPublisher.clear_output = flushing_first(LiteDisplayPublisher.clear_output)
    LiteDisplayHook.finish_displayhook = flushing_first(LiteDisplayHook.finish_displayhook)
    lite_comm.Comm.publish_msg = flushing_first(lite_comm.Comm.publish_msg)

    # a widget callback runs outside any cell: what it printed is sent when it returns
    manager = pyodide_kernel.kernel_instance.comm_manager
    for name in ("comm_msg", "comm_open"):
        handler = getattr(manager, name, None)
        if handler is not None:
            def handled(*args, _handler=handler, **kwargs):
                try:
                    return _handler(*args, **kwargs)
                finally:
                    limiter.flush_all() if limiter.in_cell else limiter.end_cell()
            setattr(manager, name, handled)

    shell = pyodide_kernel.ipython_shell
    def pre_run_cell(*_):
        limiter.end_cell()
        limiter.in_cell = True

    def post_run_cell(*_):
        limiter.end_cell()
        limiter.in_cell = False

    shell.events.register("pre_run_cell", pre_run_cell)
    shell.events.register("post_run_cell", post_run_cell)
    return limiter
