"""Turn the headless grader's per-submission records into the gradebook (run by tools/grade.mjs).

    python tools/gradebook.py OUT_DIR

Reads OUT_DIR/records/*.json (one per submission: the session's rlf.grade/1 report, or the
reason grading failed, plus what the browser runner itself observed) and writes
OUT_DIR/gradebook.csv, OUT_DIR/gradebook.json and OUT_DIR/feedback/<student>__<lesson>.txt.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "py"))
from rlf.grading.gradebook import write_csv, write_json  # noqa: E402
from rlf.grading.results import GradeReport, Verdict  # noqa: E402


def report_of(rec: dict) -> GradeReport:
    if rec.get("report") is None:
        # the runner caught the submission forging its own results: flagged, not just rejected
        forged = rec.get("code") == "fake-grader-output"
        return GradeReport(lesson=rec.get("lesson") or "?", student=rec.get("student") or "?",
                           status="tampered" if forged else "rejected",
                           verdicts=[Verdict(rec.get("code", "grader-error"), "tamper" if forged else "error", rec["error"])])
    rep = GradeReport.from_dict(rec["report"])
    extra = []
    if rec.get("tamper"):
        extra.append(Verdict("runtime-tamper", "tamper",
                             "changed by the submission (seen by the runner): " + ", ".join(rec["tamper"][:5])))
    if rec.get("truncated"):
        extra.append(Verdict("output-truncated", "warning", "output beyond the limit was dropped"))
    rep.verdicts.extend(extra)
    if any(v.severity == "tamper" for v in extra) and rep.status != "tampered":
        rep.raw_points = rep.points
        rep.status = "tampered"
        for r in rep.results:
            r.points = 0.0
            r.status = "tampered"
            r.feedback = ["Not scored: the submission was flagged for review (see verdicts)."]
    return rep


def main(out: Path) -> int:
    batch = out / "batch.json"  # this batch's records (an earlier batch may have left others)
    if batch.exists():
        paths = [out / "records" / n for n in json.loads(batch.read_text())["records"]]
    else:
        paths = sorted((out / "records").glob("*.json"))
    records = [json.loads(p.read_text()) for p in paths]
    reports = [report_of(r) for r in records]
    write_csv(reports, out / "gradebook.csv")
    write_json(reports, out / "gradebook.json")
    fb = out / "feedback"
    fb.mkdir(exist_ok=True)
    used: set[Path] = set()  # (not what is on disk: a rerun writes the same files again)
    for rec, rep in zip(records, reports):
        name = re.sub(r"[^A-Za-z0-9._-]+", "_", f"{rep.student}__{rep.lesson}")
        path, n = fb / f"{name}.txt", 1
        while path in used:  # the same student and lesson twice in one batch: keep both
            n += 1
            path = fb / f"{name}-{n}.txt"
        used.add(path)
        path.write_text(rep.text() + f"\n(file: {rec.get('file')})\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
