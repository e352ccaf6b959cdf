"""Write the measured spreads into the lessons: replaces each ``{{phrase:CLAIM}}`` and each
earlier spread phrase of that claim by ``training_claims.spread_phrase`` of the committed
spread (``tests/fixtures/training-spread.jsonl``). Run it after re-measuring."""

import json
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_training_claims import LESSON_QUOTES, SPREAD  # noqa: E402
from training_claims import spread_phrase  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
rows = [json.loads(x) for x in SPREAD.read_text().splitlines() if x.strip()]
for lesson, claims in LESSON_QUOTES.items():
    path = ROOT / "lessons" / f"{lesson}.md"
    text = path.read_text(encoding="utf-8")
    for claim in claims:
        text = text.replace("{{phrase:" + claim + "}}", spread_phrase(rows, claim))
    path.write_text(text, encoding="utf-8")
    print(lesson, "ok")
