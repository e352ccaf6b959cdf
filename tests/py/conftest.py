"""Test-wide settings. One BLAS thread: on small shared machines threaded OpenBLAS made the
agents' small matmuls tens of times slower (npm test sets the same variables)."""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
