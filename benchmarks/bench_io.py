"""I/O benchmark: read throughput of `ccr_replay.io` against a raw rosbags iteration, and peak
memory (streaming: it must not grow with the log).

Generates a log of ≥ 200 MB (raw bgr8 640×480 camera at 30 Hz plus pose, wrench and oracle at
200 Hz) into benchmarks/out/ (git-ignored), then, each in a fresh subprocess:

- baseline: rosbags `AnyReader.messages()` over every message, no deserialization;
- baseline+: the same plus `AnyReader.deserialize` of every message;
- ours: `open_log(...).stream()` consumed entirely (poses and wrenches projected to P, frames
  wrapped lazily, pixels not decoded);
- ours+pixels: `frames()` with `image()` on every frame.

Prints MB/s, messages/s, the ratio to the baseline, and the peak RSS of each subprocess, for the
full log and for a quarter-length log (peak RSS should not scale with the length).

    .venv/bin/python benchmarks/bench_io.py [--mb 200] [--format mcap|bag|rosbag2-mcap]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

OUT = Path(__file__).resolve().parent / "out"


def generate(path: Path, fmt: str, megabytes: float) -> tuple[int, int]:
    """Write the benchmark log; returns (bytes, messages)."""
    import numpy as np

    from ccr_replay.io import LogWriter, typestore

    T = typestore().types
    frame_bytes = 640 * 480 * 3
    n_frames = int(megabytes * 1e6 / frame_bytes) + 1
    n_steps = int(n_frames * 200 / 30)
    base = np.tile(np.arange(640, dtype=np.uint8), (480, 1))

    def header(t):
        return T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9),
            frame_id="base",
        )

    V = T["geometry_msgs/msg/Vector3"]
    count = 0
    with LogWriter(path, fmt) as w:
        for k in range(n_steps):
            t = 1_700_000_000_000_000_000 + k * 5_000_000
            pose = T["geometry_msgs/msg/PoseStamped"](
                header=header(t),
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=0.3, y=0.0, z=0.1 + 1e-5 * k),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=0.5, y=-0.5, z=-0.5, w=0.5),
                ),
            )
            wrench = T["geometry_msgs/msg/WrenchStamped"](
                header=header(t),
                wrench=T["geometry_msgs/msg/Wrench"](
                    force=V(x=-5.0, y=0.1, z=0.0), torque=V(x=0.0, y=0.0, z=0.01)
                ),
            )
            w.write("/ccr/ee_pose", "geometry_msgs/msg/PoseStamped", t, pose)
            w.write("/ccr/ft_wrench", "geometry_msgs/msg/WrenchStamped", t, wrench)
            count += 2
            if k == 0 or (k * 30) // 200 != ((k - 1) * 30) // 200:  # 30 Hz
                img = np.dstack([base + np.uint8(k % 256), base, base])
                msg = T["sensor_msgs/msg/Image"](
                    header=header(t),
                    height=480,
                    width=640,
                    encoding="bgr8",
                    is_bigendian=0,
                    step=640 * 3,
                    data=np.ascontiguousarray(img).reshape(-1),
                )
                w.write("/ccr/camera/image_raw", "sensor_msgs/msg/Image", t, msg)
                count += 1
    size = sum(f.stat().st_size for f in path.rglob("*")) if path.is_dir() else path.stat().st_size
    return size, count


def _child(mode: str, path: str) -> None:
    """Run one measurement in this (fresh) process and print a JSON line."""
    import resource

    from rosbags.highlevel import AnyReader

    from ccr_replay.io import open_log, typestore

    typestore()
    t0 = time.perf_counter()  # imports excluded from the timing
    n = 0
    if mode.startswith("baseline"):
        with AnyReader([Path(path)], default_typestore=typestore()) as r:
            for conn, _, raw in r.messages():
                if mode == "baseline+":
                    r.deserialize(raw, conn.msgtype)
                n += 1
    else:
        prof = Path(path).parent / "bench_profile.toml"
        with open_log(path, prof) as log:
            if mode == "ours":
                for _ in log.stream():
                    n += 1
            else:
                for f in log.frames():
                    f.image()
                    n += 1
    dt = time.perf_counter() - t0
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps({"mode": mode, "seconds": dt, "messages": n, "peak_rss_mb": rss_mb}))


def measure(mode: str, path: Path) -> dict:
    res = subprocess.run(
        [sys.executable, __file__, "--child", mode, str(path)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mb", type=float, default=200.0, help="log size to generate [MB]")
    ap.add_argument("--format", default="mcap")
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(*args.child)
        return
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_profile.toml").write_text(
        'name = "bench"\n[topics]\nimage = "/ccr/camera/image_raw"\n'
    )
    suffix = {"mcap": ".mcap", "bag": ".bag"}.get(args.format, "")
    rows = []
    for label, mb in (("full", args.mb), ("quarter", args.mb / 4)):
        path = OUT / f"bench_{label}_{int(mb)}mb{suffix}"
        if path.exists():
            import shutil

            shutil.rmtree(path) if path.is_dir() else path.unlink()
        t0 = time.perf_counter()
        size, count = generate(path, args.format, mb)
        print(
            f"generated {path.name}: {size / 1e6:.1f} MB, {count} messages "
            f"in {time.perf_counter() - t0:.1f} s"
        )
        base = None
        for mode in ("baseline", "baseline+", "ours", "ours+pixels"):
            m = measure(mode, path)
            mbps = size / 1e6 / m["seconds"]
            if mode == "baseline":
                base = m["seconds"]
            rows.append(
                (
                    label,
                    mode,
                    m["seconds"],
                    mbps,
                    m["messages"] / m["seconds"],
                    m["seconds"] / base,
                    m["peak_rss_mb"],
                )
            )
    print()
    print(
        f"{'log':8} {'reader':12} {'s':>7} {'MB/s':>8} {'msgs/s':>10} {'t/baseline':>10} "
        f"{'peak RSS MB':>12}"
    )
    for r in rows:
        print(f"{r[0]:8} {r[1]:12} {r[2]:7.2f} {r[3]:8.1f} {r[4]:10.0f} {r[5]:10.2f} {r[6]:12.1f}")
    full = {r[1]: r[6] for r in rows if r[0] == "full"}
    quarter = {r[1]: r[6] for r in rows if r[0] == "quarter"}
    print()
    for mode in ("ours", "ours+pixels"):
        print(
            f"peak RSS full/quarter ({mode}): {full[mode] / quarter[mode]:.2f} "
            "(1.0 = constant memory; 4.0 = proportional to the log)"
        )


if __name__ == "__main__":
    main()
