"""Wall time of `jounce ride` for two binaries, interleaved, min of N runs each (start-up and
files included):

    python3 benches/ride_cost.py OLD_BIN NEW_BIN [N]
"""

import subprocess
import sys
import tempfile
import time

old, new = sys.argv[1], sys.argv[2]
n = int(sys.argv[3]) if len(sys.argv) > 3 else 5
RUNS = [
    "--preset half-car --road iso8608:C --speed 20 --length 1000",
    "--preset half-car --road iso8608:C --speed 20 --length 1000 --method rk45",
    "--preset full-car --road iso8608:C --speed 20 --length 1000",
    "--preset full-car --road iso8608:C --speed 20 --length 1000 --method rk45",
    "--preset quarter-car-stops --road bump:0.08:0.5 --speed 15 --length 30",
]
print("| ride | old | new | new / old |")
print("|---|---|---|---|")
with tempfile.TemporaryDirectory() as out:
    for args in RUNS:
        best = {"old": float("inf"), "new": float("inf")}
        for _ in range(n):
            for name, binary in (("old", old), ("new", new)):
                t0 = time.perf_counter()
                subprocess.run([binary, "ride", *args.split(), "--out", f"{out}/{name}", "--force"],
                               check=True, capture_output=True)
                best[name] = min(best[name], time.perf_counter() - t0)
        print(f"| `{args}` | {best['old']:.3f} s | {best['new']:.3f} s | {best['new'] / best['old']:.2f}x |", flush=True)
