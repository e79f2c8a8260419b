"""Single-threaded BLAS for the tests too (see dock_learning/__init__.py for why)."""

import os

for _var in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_var, '1')
