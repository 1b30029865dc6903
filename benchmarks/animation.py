"""Time of ``scara-ocp animate --side-by-side`` on a study's results folder.

    python benchmarks/animation.py [RESULT_DIR]     (default results/seed_standard_cycle;
                                                      run the study first, it holds the CSVs)

Prints the frames, the wall-clock and CPU times of rendering and encoding, and the file
size, for real time and for 4× slow motion. The figure is drawn once and each frame
redraws only its moving artists (blitting), see scara_ocp/viz/animation.py.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from PIL import Image  # noqa: E402

from scara_ocp.viz.animation import side_by_side  # noqa: E402

folder = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results/seed_standard_cycle")
print(f"{'slow':>5s} {'frames':>7s} {'wall s':>8s} {'CPU s':>7s} {'size kB':>8s}")
with tempfile.TemporaryDirectory() as scratch:
    for slow in (1.0, 4.0):
        wall, cpu = time.perf_counter(), time.process_time()
        path = side_by_side(folder, out=Path(scratch) / f"slow{slow:g}.gif", slow=slow)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        with Image.open(path) as image:
            frames = image.n_frames
        print(f"{slow:5g} {frames:7d} {wall:8.2f} {cpu:7.2f} {path.stat().st_size / 1e3:8.0f}")
