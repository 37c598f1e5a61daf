"""One cold start, as a live application has it: a new process imports skpose, loads a saved
model and corrects the first two frames of a stream.

    python benchmarks/cold_start.py MODEL.joblib FRAMES.npy [--verbose]

``benchmarks/speed.py`` runs it in subprocesses, with numba and with
``SKPOSE_DISABLE_NUMBA=1``, one after the other, and times each whole process.
It imports nothing the application would not: no generator, no benchmark code.
"""

import sys
import time

t0 = time.perf_counter()
import skpose  # noqa: E402,F401

t1 = time.perf_counter()
import joblib  # noqa: E402
import numpy as np  # noqa: E402

model = joblib.load(sys.argv[1])
frames = np.load(sys.argv[2])
t2 = time.perf_counter()
live = model.stream()
live.update(frames[0])
t3 = time.perf_counter()
live.update(frames[1])
t4 = time.perf_counter()
if "--verbose" in sys.argv:
    print(f"import {t1 - t0:.3f} s, load {t2 - t1:.3f} s, frame 0 {t3 - t2:.3f} s, frame 1 {t4 - t3:.3f} s, "
          f"total {t4 - t0:.3f} s; compiled kernels: {skpose._fastpath.available()}")
