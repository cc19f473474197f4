"""The cost of running a sweep on Dask instead of in-process, side by side in one run.

    python benches/dask_sweep.py [POINTS] [REPORT.md]

Times `jounce.sweep` of quarter-car-stops (0.03 m, 0.8-3 Hz, POINTS points, default 48) in
this process (rayon over the machine's cores), then on a `dask.distributed.LocalCluster` of
two single-threaded worker processes (rayon limited to one thread in each) with 2, 8 and
POINTS tasks; median of 3 runs each. Checks that every Dask result is bit-identical to the
local one. Prints a Markdown report (and writes it to REPORT.md if given). Needs the `jounce`
package with pandas and dask[distributed] installed.
"""

import os
import statistics
import sys
import time

import numpy as np


def main() -> None:
    points = int(sys.argv[1]) if len(sys.argv) > 1 else 48
    report = sys.argv[2] if len(sys.argv) > 2 else None
    import jounce
    from dask.distributed import Client, LocalCluster

    kw = dict(preset="quarter-car-stops", f_min=0.8, f_max=3.0, points=points, amplitude=0.03)

    def timed(f, n=3, client=None):
        ts, out = [], None
        for _ in range(n):
            if client is not None:
                # identical tasks share keys: wait until the cluster holds no result of the
                # previous run, so that nothing is served from memory
                deadline = time.time() + 10
                while client.who_has() and time.time() < deadline:
                    time.sleep(0.05)
            t0 = time.perf_counter()
            out = f()
            ts.append(time.perf_counter() - t0)
        return statistics.median(ts), out

    t_local, local = timed(lambda: jounce.sweep(**kw))
    ref = np.ascontiguousarray(local.to_numpy(dtype=float)).view(np.uint64)
    os.environ["RAYON_NUM_THREADS"] = "1"  # inherited by the worker processes
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    rows = []
    try:
        # warm the workers (import, first plan) on another study, so no key is shared
        jounce.sweep(preset="paper", f_min=1.0, f_max=2.0, points=4, client=client)
        for tasks in (2, 8, points):
            t, df = timed(lambda: jounce.sweep(client=client, tasks=tasks, **kw), client=client)
            same = np.array_equal(np.ascontiguousarray(df.to_numpy(dtype=float)).view(np.uint64), ref)
            rows.append((tasks, t, same))
    finally:
        client.close()
        cluster.close()
    lines = [
        f"quarter-car-stops sweep, {points} points, {os.cpu_count()} cores:",
        "",
        "| run | median of 3 | / local | bit-identical |",
        "|---|---|---|---|",
        f"| in-process (rayon) | {t_local * 1e3:.1f} ms | 1 | - |",
    ]
    for tasks, t, same in rows:
        lines.append(
            f"| Dask LocalCluster, 2 workers x 1 thread, {tasks} tasks | {t * 1e3:.1f} ms | {t / t_local:.2f} | {'yes' if same else 'NO'} |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    if report:
        with open(report, "w") as f:
            f.write(text)
    if not all(same for _, _, same in rows):
        sys.exit("a Dask result differs from the local one")


if __name__ == "__main__":
    main()
