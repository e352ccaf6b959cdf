"""Test-wide settings. One BLAS thread: on small shared machines threaded OpenBLAS made the
agents' small matmuls tens of times slower (npm test sets the same variables)."""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

# Shared test helpers next to this file (training_claims) import by name; pytest's importlib
# mode does not put the test folder on sys.path by itself.
import sys as _sys
from pathlib import Path as _Path

_sys.path.insert(0, str(_Path(__file__).resolve().parent))
