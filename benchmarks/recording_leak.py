"""Write many Rerun recordings in one process and watch threads and memory.

    python benchmarks/recording_leak.py                 # 200 recordings of 601 rows, report every 20
    python benchmarks/recording_leak.py --rows 6001     # bigger runs
    python benchmarks/recording_leak.py --naive         # rerun-sdk's own send_blueprint, no sweep

Prints threading.active_count(), the kernel's thread count (/proc/self/status Threads) and the
resident set size every --every recordings, then the time of one write. With hsavctl's writer both
counts stay flat; --naive shows what rerun-sdk 0.41 does otherwise (+4 threads and a few hundred
KiB to a few MiB per recording).
"""

from __future__ import annotations

import argparse
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from hsavctl.io import recording as R
from hsavctl.sim.columns import COLUMNS


def synthetic_columns(n: int, dt_s: float = 0.1) -> dict[str, np.ndarray]:
    t = np.arange(n) * dt_s
    return {name: t.copy() if name == "time_s" else np.sin(0.05 * (i + 1) * t) + 0.1 * i
            for i, name in enumerate(COLUMNS)}


def proc_status() -> dict[str, str]:
    try:
        with open("/proc/self/status") as fh:
            return dict(line.rstrip("\n").split(":\t", 1) for line in fh if ":\t" in line)
    except OSError:  # not Linux
        return {}


def snapshot() -> str:
    st = proc_status()
    rss_mib = int(st.get("VmRSS", "0 kB").split()[0]) / 1024
    return (f"threading.active_count={threading.active_count():3d}  "
            f"Threads={st.get('Threads', '?'):>4}  RSS={rss_mib:7.1f} MiB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=200, help="recordings to write")
    ap.add_argument("--every", type=int, default=20, help="report every N recordings")
    ap.add_argument("--rows", type=int, default=601, help="rows per recording")
    ap.add_argument("--naive", action="store_true",
                    help="use RecordingStream.send_blueprint and skip the orphan sweep (shows the leak)")
    args = ap.parse_args()

    if args.naive:
        R._send_blueprint = lambda rec, bp, **kw: rec.send_blueprint(bp, **kw)
        R._release_finished_streams = lambda: None

    cols = synthetic_columns(args.rows)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "recording.rrd"
        R.write_recording(out, cols, run_id="warm-up", scenario_yaml="name: warm-up\n")  # imports, allocator
        print(f"{'start':>6}  {snapshot()}")
        t0 = time.perf_counter()
        for i in range(1, args.count + 1):
            R.write_recording(out, cols, run_id=f"run-{i:04d}", scenario_yaml=f"name: run-{i}\n", title=f"run {i}")
            if i % args.every == 0:
                print(f"{i:6d}  {snapshot()}")
        per_write = (time.perf_counter() - t0) / args.count
        print(f"mean write time: {per_write * 1e3:.1f} ms for {args.rows} rows x {len(R.SERIES)} series "
              f"({out.stat().st_size / 2**20:.2f} MiB each)")

        big = synthetic_columns(6001)
        times = []
        for k in range(5):
            t = time.perf_counter()
            R.write_recording(out, big, run_id=f"big-{k}", scenario_yaml="name: big\n")
            times.append(time.perf_counter() - t)
        print(f"6001 rows x {len(R.SERIES)} series: median {np.median(times) * 1e3:.1f} ms "
              f"(min {min(times) * 1e3:.1f}, max {max(times) * 1e3:.1f}), {out.stat().st_size / 2**20:.2f} MiB")
        print(f"{'end':>6}  {snapshot()}")


if __name__ == "__main__":
    main()
