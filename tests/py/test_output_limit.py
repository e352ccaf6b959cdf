"""The kernel's output limits (site/lite/rlf_output_limit.py): coalesced sends, a per-cell cap
with a note that says what was left out, and nothing lost or reordered below the cap."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("rlf_output_limit", ROOT / "site" / "lite" / "rlf_output_limit.py")
lim = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(lim)


class Stream:
    def __init__(self, name="stdout"):
        self.name = name


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def _limiter():
    sent, notes, clock = [], [], Clock()
    limiter = lim.OutputLimiter(lambda s, text: sent.append((s.name, text)),
                                lambda state, text, final: notes.append((text, final)), clock)
    return limiter, sent, notes, clock


def test_a_few_prints_go_out_at_once_as_before():
    limiter, sent, notes, _ = _limiter()
    out = Stream()
    for i in range(3):
        limiter.write(out, str(i))
        limiter.write(out, "\n")
    assert sent == [("stdout", "0"), ("stdout", "\n"), ("stdout", "1"), ("stdout", "\n"), ("stdout", "2"), ("stdout", "\n")]
    assert notes == []


def test_a_flood_is_coalesced_to_the_rate_and_nothing_below_the_cap_is_lost_or_reordered():
    limiter, sent, notes, clock = _limiter()
    out = Stream()
    n = 1500  # below HEAD_LINES
    for i in range(n):
        clock.t += 0.0001  # 10,000 writes a second
        limiter.write(out, f"{i}\n")
    limiter.end_cell()
    text = "".join(t for _, t in sent)
    assert text == "".join(f"{i}\n" for i in range(n))
    seconds = n * 0.0001
    assert len(sent) <= lim.BURST + seconds * lim.RATE + 2  # 20 + 3 + the end-of-cell send
    assert notes == []


def test_past_the_cap_the_rest_is_counted_and_the_note_shows_the_last_lines():
    limiter, sent, notes, clock = _limiter()
    out = Stream()
    n = lim.HEAD_LINES + 500
    for i in range(n):
        clock.t += 0.001
        limiter.write(out, f"line {i}\n")
    limiter.end_cell()
    text = "".join(t for _, t in sent)
    assert text == "".join(f"line {i}\n" for i in range(lim.HEAD_LINES))
    final, is_final = notes[-1]
    assert is_final and "still running" not in final
    assert final.startswith(f"[output truncated: 500 more lines ({sum(len(f'line {i}') + 1 for i in range(lim.HEAD_LINES, n)):,} characters) not shown")
    assert final.endswith("\n".join(f"line {i}" for i in range(n - lim.TAIL_LINES, n)))
    # updates while it ran: at most every NOTE_EVERY seconds (0.5 s of a 0.5 s flood here)
    assert 2 <= len(notes) <= 3 and "(still running)" in notes[0][0]


def test_the_character_cap_holds_for_one_huge_write_and_a_new_cell_starts_afresh():
    limiter, sent, notes, _ = _limiter()
    out = Stream()
    limiter.write(out, "x" * (lim.HEAD_CHARS + 10))
    limiter.end_cell()
    assert sum(len(t) for _, t in sent) == lim.HEAD_CHARS
    assert "10 characters" in notes[-1][0] and notes[-1][0].endswith("x" * 10)
    sent.clear()
    limiter.write(out, "next cell\n")
    assert sent == [("stdout", "next cell\n")]


def test_flush_and_other_outputs_send_what_waits_in_order():
    limiter, sent, _, clock = _limiter()
    out, err = Stream(), Stream("stderr")
    for i in range(lim.BURST):
        limiter.write(out, "a")
    limiter.write(out, "waits")  # the burst is spent: this waits
    limiter.write(err, "e")  # no token yet either
    assert sent[-1] == ("stdout", "a") and len(sent) == lim.BURST
    limiter.flush(out)  # print(..., flush=True) in a flood: still rate-limited
    assert len(sent) == lim.BURST
    clock.t += 1.01 / lim.RATE
    limiter.flush(out)
    assert sent[-1] == ("stdout", "waits")
    limiter.flush_all()  # a display, a widget message or the cell's result comes next
    assert sent[-1] == ("stderr", "e")


@pytest.mark.parametrize("lines,dropped,expected", [(1, 1, "1 more line (1 characters)"), (3, 9, "3 more lines (9 characters)")])
def test_the_note_says_how_much_was_left_out(lines, dropped, expected):
    assert expected in lim.note_text("stdout", lines, dropped, [], final=True)
    assert lim.note_text("stderr", lines, dropped, ["z"], final=False).startswith("[error output truncated")
