"""The one student-id rule (rlf.grading.ids): the shared vectors, and the JavaScript twin
(site/src/shell/student-id.js) against Python on every code point and on random ids.

    .venv/bin/python tests/py/test_student_ids.py     # rewrite tests/fixtures/student-ids.json
"""

from __future__ import annotations

import json
import random
import shutil
import subprocess
import sys
import unicodedata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "py"))

from rlf.grading.ids import id_file_stem, printable, student_id_problem, student_key  # noqa: E402

VECTORS = ROOT / "tests" / "fixtures" / "student-ids.json"
MODULE = ROOT / "site" / "src" / "shell" / "student-id.js"

IDS = ["alice", " Alice ", "ALICE", "ＡＬＩＣＥ", "roß", "ross", "ROSS", "Roß", "ẞ", "ﬁona", "ǅemal", "İstanbul", "ıi",
       "Σίσυφος", "ΣΊΣΥΦΟΣ", "Ꭰꭰᏸ", "e\u0301", "é", "ǰ", "Ⅻ", "①", "µ", "\u212a", "a.b@uni-x", "A.B@UNI-X", "s123",
       "", "   ", "\t\n", "\u00a0alice\u3000", "alice\n", "a\x1b[31m", "a\nb", "a\rb", "bob\u202e", "zero\u200bwidth",
       "tab\there", "del\x7f", "c1\x9b", "x" * 64, "x" * 65, "x" * 300, "a b/c", "a_b_c", "../../etc/passwd", ".hidden",
       "-rf", "CON", "=HYPERLINK(1)", "@x", "😀", "\U0001F469\u200d\U0001F4BB", "\ud800", "a~b", "名前"]


def _entry(i: str) -> dict:
    return {"id": i, "key": student_key(i), "problem": student_id_problem(i), "stem": id_file_stem(i)}


def write_vectors() -> None:
    doc = {"about": "Student ids and what the one id rule makes of them: key (student_key / studentKey), problem "
           "(student_id_problem / studentIdProblem), stem (id_file_stem / idFileStem). Read by "
           "tests/py/test_student_ids.py and tests/js/student-id.test.js; written by the former from "
           "py/rlf/grading/ids.py.",
           "vectors": [_entry(i) for i in IDS]}
    VECTORS.write_text(json.dumps(doc, indent=1, ensure_ascii=True) + "\n", encoding="utf-8")


def test_python_matches_the_shared_vectors():
    vectors = json.loads(VECTORS.read_text(encoding="utf-8"))["vectors"]
    assert [v["id"] for v in vectors] == IDS
    assert [_entry(v["id"]) for v in vectors] == vectors


def test_ids_that_fold_together_share_a_key_and_nothing_else_does():
    assert student_key("roß") == student_key("ross") == student_key("ROSS") == student_key("RO\u1e9e")
    assert student_key("Σίσυφος") == student_key("ΣΊΣΥΦΟΣ") and student_key("é") == student_key("e\u0301")
    assert student_key("alice") != student_key("alice2") and student_key("ıi") != student_key("ii")
    stems = {id_file_stem(i) for i in IDS}
    assert len(stems) == len(IDS)  # every id its own file name
    assert max(len(s) for s in stems) <= 64 and all("/" not in s and s not in (".", "..") for s in stems)
    assert id_file_stem("a.b@uni-x") == "a.b@uni-x"  # the page's ids (with "@") are their own names


def test_a_key_and_a_printable_text_hold_no_control_character():
    for i in IDS:
        for text in (student_key(i), printable(i)):
            assert not any(unicodedata.category(ch) in ("Cc", "Cf", "Zl", "Zp", "Cs") for ch in text), repr(i)


def _node(script: str, stdin: str) -> str:
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    p = subprocess.run([node, "--input-type=module", "-e", script], input=stdin, capture_output=True,
                       text=True, encoding="utf-8", timeout=120, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    return p.stdout


_JS = f"""
import {{ readFileSync }} from "node:fs";
import {{ studentKey, studentIdProblem, idFileStem }} from {json.dumps(MODULE.as_uri())};
const {{ ids, stems }} = JSON.parse(readFileSync(0, "utf8"));
process.stdout.write(JSON.stringify(ids.map((id) => [studentKey(id), studentIdProblem(id)].concat(stems ? [idFileStem(id)] : []))));
"""


def test_javascript_agrees_on_the_code_points_python_knows():
    """Each code point of the BMP that Python's Unicode tables assign, and every astral one that
    the rule changes (a sample of the rest: CJK and the like, which it keeps), alone and between
    letters (NFKC composes across neighbours): the same key and problem in both languages
    (stems: the other tests)."""
    cps = [c for c in range(0x110000) if not 0xD800 <= c < 0xE000 and unicodedata.category(chr(c)) != "Cn"
           and (c < 0x10000 or c % 61 == 0 or student_key(chr(c)) != chr(c) or student_id_problem(chr(c)))]
    ids = [chr(c) for c in cps] + [f"A{chr(c)}b" for c in cps[::7]]
    got = json.loads(_node(_JS, json.dumps({"ids": ids, "stems": False})))
    want = [[student_key(i), student_id_problem(i)] for i in ids]
    bad = [(ids[n], g, w) for n, (g, w) in enumerate(zip(got, want)) if g != w]
    assert not bad, bad[:5]


def test_javascript_agrees_on_random_ids():
    rng = random.Random(30)
    alphabet = "aAsSßẞıIİiσςΣ \t\n\x1b\u202e\u200d\u0301e~@._-/ﬁ①Ｋ\u212aᏸꭰ😀\ufeff\u00a0\u3000名"
    ids = ["".join(rng.choice(alphabet) for _ in range(rng.randrange(0, 12))) for _ in range(3000)]
    ids += ["".join(rng.choice(alphabet) for _ in range(rng.randrange(40, 300))) for _ in range(50)]
    got = json.loads(_node(_JS, json.dumps({"ids": ids, "stems": True})))
    want = [[student_key(i), student_id_problem(i), id_file_stem(i)] for i in ids]
    assert [i for i, g, w in zip(ids, got, want) if g != w] == []


if __name__ == "__main__":
    write_vectors()
