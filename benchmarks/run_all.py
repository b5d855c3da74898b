"""Run every benchmark in this folder, one after the other (`make bench`)."""

from __future__ import annotations

import pathlib
import subprocess
import sys

HERE = pathlib.Path(__file__).parent

for script in ("track_bench.py", "learning_bench.py", "lwpr_bench.py", "render_bench.py"):
    if (HERE / script).exists():
        print(f"== {script}", flush=True)
        subprocess.run([sys.executable, str(HERE / script)], check=True)
