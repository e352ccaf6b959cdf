"""Measure the seed-to-seed and CPU-to-CPU spread of the lessons' long trainings.

    OPENBLAS_NUM_THREADS=1 OPENBLAS_CORETYPE=Prescott .venv/bin/python \\
        tests/py/measure_training_spread.py --claims ppo,a2c --seeds 0-9 >> reports/spread.jsonl

One JSON line per run: the claim, the seed, the OpenBLAS core type and numpy SIMD features in
force, the kernel backend, and the summary of ``training_claims.summary``. The budgets and
seed counts in ``test_training_claims.py`` are chosen from these lines (the arithmetic is in
its docstrings); ``--report`` prints the per-claim table they were read from.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "py"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from training_claims import BUG_VARIANTS, CLAIMS, run_bug_variant, summary  # noqa: E402


def _seeds(spec: str) -> list[int]:
    out: list[int] = []
    for part in spec.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def _core() -> str:
    return os.environ.get("OPENBLAS_CORETYPE") or "default"


def measure(claims: list[str], seeds: list[int]) -> None:
    for seed in seeds:
        for name in claims:
            t0 = time.perf_counter()
            if name.startswith("bug:"):
                res = run_bug_variant(name[4:], seed)
            else:
                res = CLAIMS[name].run(seed)
            row = {"claim": name, "seed": seed, "core": _core(),
                   "npy_disabled": os.environ.get("NPY_DISABLE_CPU_FEATURES", ""),
                   "kernels": os.environ.get("RLF_KERNELS", "auto"),
                   "seconds": round(time.perf_counter() - t0, 2), **summary(res)}
            print(json.dumps(row), flush=True)


def report(path: str) -> None:
    import math
    from collections import defaultdict

    rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
    by = defaultdict(list)
    for r in rows:
        by[r["claim"]].append(r)
    for name, rs in sorted(by.items()):
        steps = [r["steps_to_475"] for r in rs]
        solved = [s for s in steps if s is not None]
        logs = [math.log(s) for s in solved]
        mu = sum(logs) / len(logs) if logs else float("nan")
        sd = (sum((x - mu) ** 2 for x in logs) / (len(logs) - 1)) ** 0.5 if len(logs) > 1 else float("nan")
        print(f"{name:22s} runs {len(rs):3d} unsolved {len(steps) - len(solved):2d} "
              f"min {min(solved, default=0):>8,} median {sorted(solved)[len(solved) // 2] if solved else 0:>8,} "
              f"max {max(solved, default=0):>8,}  log-mean {mu:.3f} log-sd {sd:.3f}  "
              f"best100 {min((r['best_mean100'] for r in rs if 'best_mean100' in r), default=float('nan')):.1f}"
              f"-{max((r['best_mean100'] for r in rs if 'best_mean100' in r), default=float('nan')):.1f}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--claims", default=",".join(CLAIMS), help=f"comma list of {list(CLAIMS)} or bug:{list(BUG_VARIANTS)}")
    p.add_argument("--seeds", default="0-9")
    p.add_argument("--report", metavar="JSONL", help="print the per-claim table of a spread file and exit")
    a = p.parse_args()
    if a.report:
        return report(a.report)
    measure(a.claims.split(","), _seeds(a.seeds))


if __name__ == "__main__":
    main()
