"""Salted digests of answer keys, for exercises with instant feedback (see :mod:`.keys`).

>>> d = digest("0123456789abcdef", "s3-a1", "mcq", "1")
>>> len(d), d == digest("0123456789abcdef", "s3-a1", "mcq", "1"), d == digest("x", "s3-a1", "mcq", "1")
(64, True, False)
"""

from __future__ import annotations

import hashlib

DOMAIN = "rlf.key/1"

__all__ = ["DOMAIN", "digest", "bucket_text", "make_salt"]


def make_salt(lesson: str, exercise_id: str, secret: str = "") -> str:
    """Deterministic per-exercise salt (reproducible builds); ``secret`` may be set per term."""
    return hashlib.sha256(f"rlf.salt/1\x1f{lesson}\x1f{exercise_id}\x1f{secret}".encode()).hexdigest()[:16]


def digest(salt: str, exercise_id: str, *parts) -> str:
    text = "\x1f".join([DOMAIN, salt, exercise_id] + [str(p) for p in parts])
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def bucket_text(b) -> str:
    return b if isinstance(b, str) else f"{b[0]}:{b[1]}"
