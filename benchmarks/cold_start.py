"""One cold start, as a live application has it: a new process imports skpose, loads a saved
model and corrects the first two frames of a stream.

    python benchmarks/cold_start.py MODEL.joblib FRAMES.npy [--phases]

``benchmarks/speed.py`` runs it in subprocesses, with numba and with
``SKPOSE_DISABLE_NUMBA=1``, one after the other, and times each whole process.
It imports nothing the application would not: no generator, no benchmark code.
``--phases`` prints the wall and CPU seconds of each phase as JSON.
"""

import time

marks = [("start", time.perf_counter(), time.process_time())]
import skpose  # noqa: E402

marks.append(("import skpose", time.perf_counter(), time.process_time()))
import sys  # noqa: E402

import joblib  # noqa: E402
import numpy as np  # noqa: E402

model = joblib.load(sys.argv[1])
frames = np.load(sys.argv[2])
marks.append(("load model", time.perf_counter(), time.process_time()))
live = model.stream()
live.update(frames[0])
marks.append(("frame 0", time.perf_counter(), time.process_time()))
live.update(frames[1])
marks.append(("frame 1", time.perf_counter(), time.process_time()))
if "--phases" in sys.argv:
    import json

    phases = {b[0]: {"wall": b[1] - a[1], "cpu": b[2] - a[2]} for a, b in zip(marks, marks[1:])}
    phases["compiled kernels"] = skpose.show_versions(as_dict=True)["compiled_kernels"]
    print(json.dumps(phases))
