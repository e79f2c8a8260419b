"""Reinforcement learners for vision-based docking: LSPI+, LSPI and the paper's baselines."""

import os

# The learners make many small linear-algebra calls, where BLAS threads only cost: on this
# project's 2-core machine under load one 128 x 128 solve took 6 ms with two OpenBLAS threads
# and 0.2 ms with one. The experiment runs seeds in parallel processes instead. This takes
# effect only if numpy is not imported yet; an explicit setting always wins.
for _var in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_var, '1')
del _var
