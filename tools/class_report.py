"""The instructor's view of a graded class: ``grades/report.html`` (written by tools/gradebook.py).

Item analysis as PrairieLearn's question statistics and classical test theory do it, per lesson
of the batch:

* **difficulty**: the mean score of an exercise, as a share of its points (1 = everyone right);
* **discrimination**: the corrected point-biserial correlation, i.e. Pearson's r between the
  exercise's score and the student's score on the *rest* of the lesson (the item itself left out,
  so a one-item lesson has none). Near 0 or negative: the students who did well elsewhere did
  no better here, so the exercise measures something else (or its key is wrong);
* **unanswered**: the share of submissions with no answer (or the answer cell missing);
* **common wrong answers**: an mcq's wrong picks by option text, a number binned to 3
  significant figures (or, where each student has their own key, as a ratio to that key: "×0.9"
  is a rounding, "×10" a power of ten), a function's passed cases;
* **named mistakes**: how many students made each mistake the exercise lists (``mistakes:`` in
  its metadata, AUTHORING.md), which their feedback files name;
* **to mark**: rubric answers still awaiting a person's mark.

Exercises are sorted by how much they need attention (:func:`attention`), and every student's
totals and the lessons they have not submitted are listed. The page is one self-contained file:
Plotly's basic bundle is inlined (a data: URL) from node_modules (no network, opens from ``file://``); without
it the page still has every table, and says the charts are missing.
"""

from __future__ import annotations

import base64
import html
import json
import math
import sys
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "py"))
from rlf.grading.ids import printable  # noqa: E402

PLOTLY = ROOT / "node_modules" / "plotly.js-basic-dist-min" / "plotly-basic.min.js"
UNANSWERED = ("unanswered", "missing")
MIN_FOR_DISCRIMINATION = 5  # fewer students than this: no correlation is reported
BINS = 10  # score-distribution bars: 0-10 %, ..., 90-100 %


def _r(x: list[float], y: list[float]) -> float | None:
    """Pearson's r, or None when either side has no spread (or too few students)."""
    n = len(x)
    if n < MIN_FOR_DISCRIMINATION:
        return None
    mx, my = sum(x) / n, sum(y) / n
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    if sxx <= 1e-12 or syy <= 1e-12:
        return None
    return sum((a - mx) * (b - my) for a, b in zip(x, y)) / math.sqrt(sxx * syy)


def _answer_label(res: dict) -> str | None:
    """How a wrong answer is binned with others like it (None: nothing to bin)."""
    d = res.get("details") or {}
    kind = res.get("kind")
    if kind == "mcq" and d.get("answer"):
        return " + ".join(str(x) for x in d["answer"])
    if kind == "numeric" and isinstance(d.get("answer"), (int, float)):
        if isinstance(d.get("ratio"), (int, float)):  # each student has their own key
            return f"×{d['ratio']:.2g} of the student's key"
        return f"{d['answer']:.3g}"
    if kind == "code" and "passed" in d:
        return f"{d['passed']} of {d.get('cases', '?')} cases pass"
    if kind == "array" and "wrong_entries" in d:
        return f"{d['wrong_entries']} of {d.get('entries', '?')} entries off"
    return None


def attention(item: dict) -> tuple[float, list[str]]:
    """How much an exercise needs its author's attention, and why: answers waiting for a mark
    first, then a negative or near-zero discrimination, a low mean, many blanks."""
    score, why = 0.0, []
    if item["to_mark"]:
        score += 3 + item["to_mark"] / max(item["n"], 1)
        why.append(f"{item['to_mark']} answer{'s' if item['to_mark'] != 1 else ''} to mark")
    d = item["discrimination"]
    if d is not None and d < 0:
        score += 2 - d
        why.append(f"negative discrimination (r = {d:.2f}): check the key")
    elif d is not None and d < 0.2:
        score += 1
        why.append(f"barely discriminates (r = {d:.2f})")
    if item["difficulty"] is not None and item["difficulty"] < 0.4:
        score += 1 + (0.4 - item["difficulty"])
        why.append(f"hard: mean {item['difficulty']:.0%}")
    for mid, count in item.get("mistakes") or []:
        if count >= max(2, 0.25 * item["n"]):
            score += count / max(item["n"], 1)
            why.append(f"{count} students made the mistake '{mid}'")
    if item["unanswered"] >= 0.25:
        score += item["unanswered"]
        why.append(f"{item['unanswered']:.0%} left it unanswered")
    return score, why


def class_stats(reports) -> dict:
    """Item analysis of a batch of grade reports (dicts or ``GradeReport``s), as plain data."""
    reps = [r.to_dict() if hasattr(r, "to_dict") else r for r in reports]
    by_lesson: dict[str, dict[str, dict]] = defaultdict(dict)  # lesson -> student -> report (last wins)
    for r in reps:
        by_lesson[str(r.get("lesson") or "?")][str(r.get("student") or "?")] = r
    students = sorted({s for per in by_lesson.values() for s in per})
    lessons, items = [], []
    for lesson in sorted(by_lesson):
        per = by_lesson[lesson]
        scores: dict[str, dict[str, tuple[float, float, dict]]] = {}
        meta: dict[str, dict] = {}
        for student, rep in per.items():
            for res in rep.get("results") or []:
                ex = str(res.get("exercise") or "")
                mx = float(res.get("max_points") or 0)
                scores.setdefault(ex, {})[student] = (float(res.get("points") or 0), mx, res)
                meta.setdefault(ex, {"kind": res.get("kind"), "max_points": mx, "open_book": (res.get("details") or {}).get("open_book"),
                                     "advisory": bool((res.get("details") or {}).get("advisory"))})
        totals = {s: sum(v[s][0] for v in scores.values() if s in v) for s in per}
        possible = sum(m["max_points"] for m in meta.values())
        pct = [100 * totals[s] / possible for s in per] if possible else []
        hist = [0] * BINS
        for p in pct:
            hist[min(BINS - 1, int(p // (100 / BINS)))] += 1
        lessons.append({"lesson": lesson, "students": len(per), "max_points": possible,
                        "mean_pct": (sum(pct) / len(pct)) if pct else None, "histogram": hist})
        for ex, got in scores.items():
            m = meta[ex]
            rows = list(got.items())
            auto = m["kind"] != "rubric"
            marked = [(s, p, mx) for s, (p, mx, res) in rows if res.get("status") != "manual" and mx > 0]
            frac = [p / mx for _, p, mx in marked]
            rest = [totals[s] - p for s, p, _ in marked]
            wrong = Counter(lab for _, (p, mx, res) in rows if p < mx - 1e-9 and res.get("status") not in UNANSWERED
                            for lab in [_answer_label(res)] if lab)
            named = Counter((res.get("details") or {}).get("mistake") for _, (_, _, res) in rows)
            named.pop(None, None)
            item = {
                "lesson": lesson, "exercise": ex, "kind": m["kind"], "max_points": m["max_points"], "n": len(rows),
                "difficulty": (sum(frac) / len(frac)) if frac else None,
                "discrimination": _r(frac, rest) if len(scores) > 1 else None,
                "unanswered": sum(res.get("status") in UNANSWERED for _, (_, _, res) in rows) / len(rows),
                "wrong_answers": wrong.most_common(3),
                "mistakes": named.most_common(),
                "to_mark": 0 if auto else sum(res.get("status") == "manual" for _, (_, _, res) in rows),
                "advisory": m["advisory"], "open_book": m["open_book"],
            }
            item["attention"], item["why"] = attention(item)
            items.append(item)
    items.sort(key=lambda i: (-i["attention"], i["lesson"], i["exercise"]))
    per_student = []
    for s in students:
        got = {lesson: by_lesson[lesson][s] for lesson in by_lesson if s in by_lesson[lesson]}
        pts = {lesson: [float(sum(float(x.get("points") or 0) for x in rep.get("results") or [])),
                        float(sum(float(x.get("max_points") or 0) for x in rep.get("results") or []))]
               for lesson, rep in got.items()}
        per_student.append({"student": s, "lessons": pts, "points": sum(p for p, _ in pts.values()),
                            "max_points": sum(m for _, m in pts.values()),
                            "missing": [lesson for lesson in sorted(by_lesson) if lesson not in got]})
    return {"schema": "rlf.class-report/1", "lessons": lessons, "items": items, "students": per_student}


# ------------------------------------------------------------------------------------ the page
def _e(x) -> str:
    """Student text as data: HTML-escaped, control and format characters as visible escapes."""
    return html.escape(printable(str(x)), quote=True)


def _pct(x) -> str:
    return "–" if x is None else f"{x:.0%}"


def _num(x, fmt="{:.2f}") -> str:
    return "–" if x is None else fmt.format(x)


CSS = """
:root { --ink: #1b1b1b; --muted: #595959; --line: #c8c8c8; --warn: #a14d00; --accent: #0072B2; }
* { box-sizing: border-box; }
body { font: 16px/1.5 system-ui, sans-serif; color: var(--ink); margin: 0 auto; padding: 1rem; max-width: 72rem; }
h1 { font-size: 1.6rem; margin: .2rem 0 .6rem; } h2 { font-size: 1.25rem; margin-top: 2rem; }
p.note { color: var(--muted); }
.scroll:focus-visible { outline: 3px solid var(--accent); outline-offset: 2px; }
.scroll { overflow-x: auto; border: 1px solid var(--line); border-radius: 6px; }
table { border-collapse: collapse; width: 100%; font-size: .95rem; }
p.cap { margin: .2rem 0 .4rem; color: var(--muted); }
.sr-only { position: absolute; width: 1px; height: 1px; overflow: hidden; clip: rect(0 0 0 0); white-space: nowrap; }
th, td { padding: .35rem .6rem; border-bottom: 1px solid var(--line); text-align: left; vertical-align: top; }
th[scope=col] { background: #f2f2f2; position: sticky; top: 0; }
td.n { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.why { color: var(--warn); }
.charts { display: grid; grid-template-columns: repeat(auto-fill, minmax(18rem, 1fr)); gap: 1rem; }
figure { margin: 0; border: 1px solid var(--line); border-radius: 6px; padding: .4rem; }
figcaption { font-size: .9rem; color: var(--muted); }
.chart { width: 100%; height: 220px; }
"""


def render_html(stats: dict, plotly_js: str | None = None, *, title: str = "Class report") -> str:
    """The report as one HTML page (Plotly inlined when given)."""
    items, lessons, students = stats["items"], stats["lessons"], stats["students"]
    out = ["<!doctype html>", '<html lang="en"><head><meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">',
           f"<title>{_e(title)}</title><style>{CSS}</style></head><body><main>",
           f"<h1>{_e(title)}</h1>",
           f'<p class="note">{len(students)} students, {len(lessons)} lessons, {len(items)} exercises. '
           "Difficulty is the mean score as a share of the points; discrimination is the correlation of an "
           "exercise's score with the rest of the lesson's (near 0 or below: it does not measure what the "
           "lesson does). Exercises that most need a look come first.</p>"]
    cap = "Per exercise: difficulty, discrimination, blanks, the commonest wrong answers and answers still to mark"
    out.append('<h2 id="items">Exercises, most in need of attention first</h2>'
               f'<p class="cap">{cap}</p><div class="scroll" tabindex="0" role="region" aria-label="exercises table, scrolls sideways"><table>'
               f'<caption class="sr-only">{cap}</caption><thead><tr>'
               + "".join(f'<th scope="col">{h}</th>' for h in ("lesson", "exercise", "kind", "n", "difficulty",
                                                             "discrimination", "unanswered", "commonest wrong answers",
                                                             "to mark", "why it is listed here"))
               + "</tr></thead><tbody>")
    for it in items:
        wrong = "; ".join([f"mistake <b>{_e(mid)}</b>: {c} students" for mid, c in it.get("mistakes") or []]
                          + [f"{_e(lab)} ({c})" for lab, c in it["wrong_answers"]]) or "–"
        tags = (" (advisory)" if it["advisory"] else "") + (" (open book)" if it["open_book"] else "")
        out.append(f"<tr><td>{_e(it['lesson'])}</td><th scope=\"row\">{_e(it['exercise'])}{_e(tags)}</th>"
                   f"<td>{_e(it['kind'])}</td><td class=\"n\">{it['n']}</td>"
                   f"<td class=\"n\">{_pct(it['difficulty'])}</td><td class=\"n\">{_num(it['discrimination'])}</td>"
                   f"<td class=\"n\">{_pct(it['unanswered'])}</td><td>{wrong}</td><td class=\"n\">{it['to_mark'] or '–'}</td>"
                   f"<td class=\"why\">{_e('; '.join(it['why'])) or '–'}</td></tr>")
    out.append("</tbody></table></div>")
    out.append('<h2 id="lessons">Score distribution per lesson</h2>')
    if plotly_js is None:
        out.append('<p class="note">The charts need Plotly, which was not found (node_modules); the table below has the same numbers.</p>')
    out.append('<div class="charts">')
    for k, les in enumerate(lessons):
        label = (f"{les['lesson']}: {les['students']} students, mean {_num(les['mean_pct'], '{:.0f}')}% of "
                 f"{les['max_points']:g} point{'' if les['max_points'] == 1 else 's'}")
        out.append(f'<figure><div class="chart" id="chart-{k}" role="img" aria-label="{_e(label)}; students per 10% band: '
                   f'{_e(", ".join(str(h) for h in les["histogram"]))}"></div><figcaption>{_e(label)}</figcaption></figure>')
    out.append("</div>")
    out.append('<p class="cap">Students per score band (share of the lesson\'s points)</p><div class="scroll" tabindex="0" role="region" aria-label="score bands table, scrolls sideways"><table><caption class="sr-only">Students per score band (share of the lesson\'s points)</caption><thead><tr>'
               '<th scope="col">lesson</th>' + "".join(f'<th scope="col">{10 * b}–{10 * b + 10}%</th>' for b in range(BINS))
               + "</tr></thead><tbody>")
    for les in lessons:
        out.append(f'<tr><th scope="row">{_e(les["lesson"])}</th>' + "".join(f'<td class="n">{h}</td>' for h in les["histogram"]) + "</tr>")
    out.append("</tbody></table></div>")
    out.append('<h2 id="students">Students</h2><p class="cap">Totals over the lessons submitted, and the '
               'lessons not submitted</p><div class="scroll" tabindex="0" role="region" aria-label="students table, scrolls sideways"><table><caption class="sr-only">Totals over the lessons submitted, and the '
               'lessons not submitted</caption><thead><tr><th scope="col">student</th><th scope="col">points</th>'
               '<th scope="col">of</th><th scope="col">lessons missing</th></tr></thead><tbody>')
    for s in sorted(students, key=lambda s: (-len(s["missing"]), s["student"])):
        out.append(f'<tr><th scope="row">{_e(s["student"])}</th><td class="n">{s["points"]:g}</td>'
                   f'<td class="n">{s["max_points"]:g}</td><td>{_e(", ".join(s["missing"])) or "–"}</td></tr>')
    out.append("</tbody></table></div></main>")
    if plotly_js is not None:
        data = [{"bands": [f"{10 * b}–{10 * b + 10}%" for b in range(BINS)], "counts": les["histogram"]} for les in lessons]
        # as a data: URL, so the page stays one file and holds no raw control character
        b64 = base64.b64encode(plotly_js.encode("utf-8")).decode("ascii")
        out.append(f'<script src="data:text/javascript;base64,{b64}"></script>')
        out.append("<script>const RLF_LESSONS = " + json.dumps(data).replace("</", "<\\/") + ";\n"
                   "RLF_LESSONS.forEach((d, k) => Plotly.newPlot(`chart-${k}`, [{type: 'bar', x: d.bands, y: d.counts, "
                   "marker: {color: '#0072B2'}, hovertemplate: '%{x}: %{y} students<extra></extra>'}], "
                   "{margin: {l: 36, r: 8, t: 8, b: 52}, xaxis: {tickangle: -45, fixedrange: true}, "
                   "yaxis: {title: {text: 'students'}, rangemode: 'tozero', dtick: 1, fixedrange: true}}, "
                   "{displayModeBar: false, responsive: true}));</script>")
    out.append("</body></html>")
    return "\n".join(out)


def write_class_report(reports, out_dir: Path) -> Path:
    """``out_dir/report.html`` and its data, ``out_dir/report.json``."""
    stats = class_stats(reports)
    plotly = PLOTLY.read_text(encoding="utf-8") if PLOTLY.exists() else None
    out_dir = Path(out_dir)
    # \u escapes: student text holds no raw control or bidi character in the file
    (out_dir / "report.json").write_text(json.dumps(stats, indent=1, ensure_ascii=True) + "\n", encoding="utf-8")
    path = out_dir / "report.html"
    path.write_text(render_html(stats, plotly), encoding="utf-8")
    return path
