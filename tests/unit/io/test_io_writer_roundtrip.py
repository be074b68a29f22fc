"""Round trip through `LogWriter` for each of the four formats, read back by rosbags' AnyReader.

Every message type we use is written; read back, values, stamps and order must be identical
(exactly: the serializations are lossless, so no tolerance is needed for floats).
"""

from __future__ import annotations

import numpy as np
import pytest
from io_builders import (
    camera_info_msg,
    command_msg,
    compressed_msg,
    image_msg,
    make_image,
    pose_stamped,
    sim_state_msg,
    tf_message,
    transform_stamped,
    wrench_stamped,
)
from rosbags.highlevel import AnyReader

from ccr_replay.io import LogWriteError, LogWriter, typestore

T0 = 1_700_000_000_000_000_000  # ns since the epoch, a realistic wall-clock start


def _messages():
    """(topic, msgtype, log time ns, message) of every type, interleaved, 3 rounds."""
    img = make_image()
    out = [
        (
            "/tf_static",
            "tf2_msgs/msg/TFMessage",
            T0,
            tf_message(
                [
                    transform_stamped(T0, "base", "plane", q=(0.7071068, 0, 0, 0.7071068)),
                    transform_stamped(T0, "base", "camera_optical", tr=(0.4, -1.0, 0.2)),
                ]
            ),
        )
    ]
    for k in range(3):
        t = T0 + 1_000_000 * (k + 1)
        out += [
            ("/p", "geometry_msgs/msg/PoseStamped", t, pose_stamped(t - 7, 0.1 * k, -0.2, 0.3)),
            ("/w", "geometry_msgs/msg/WrenchStamped", t, wrench_stamped(t - 5, (1.5, -2, k))),
            ("/img", "sensor_msgs/msg/Image", t + 1, image_msg(t, img, "bgr8")),
            ("/img_rgb", "sensor_msgs/msg/Image", t + 1, image_msg(t, img, "rgb8")),
            ("/img_mono", "sensor_msgs/msg/Image", t + 1, image_msg(t, img, "mono8")),
            ("/jpg", "sensor_msgs/msg/CompressedImage", t + 2, compressed_msg(t, img, "jpeg")),
            ("/png", "sensor_msgs/msg/CompressedImage", t + 2, compressed_msg(t, img, "png")),
            ("/ci", "sensor_msgs/msg/CameraInfo", t + 3, camera_info_msg(t)),
            ("/cmd", "ccr_msgs/msg/PrimitiveCommand", t + 4, command_msg(t, k, "pivot", "start")),
            ("/state", "ccr_msgs/msg/SimState", t + 5, sim_state_msg(t, k)),
        ]
    return out


def _plain(obj):
    """A message as nested plain data; ROS 1 spellings normalised (lower-case, no Header.seq)."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, list):
        return [_plain(v) for v in obj]
    if hasattr(obj, "__dataclass_fields__"):
        return {
            k.lower(): _plain(getattr(obj, k))
            for k in obj.__dataclass_fields__
            if k not in ("__msgtype__", "seq")
        }
    return obj


def _target(tmp_path, fmt):
    return tmp_path / {"bag": "log.bag", "mcap": "log.mcap"}.get(fmt, "log_dir")


@pytest.mark.parametrize(
    ("fmt", "compression"),
    [
        ("bag", "lz4"),
        ("rosbag2-sqlite3", None),
        ("rosbag2-mcap", "zstd"),
        ("mcap", "zstd"),
    ],
)
def test_round_trip_every_type(tmp_path, fmt, compression):
    msgs = _messages()
    path = _target(tmp_path, fmt)
    with LogWriter(path, fmt, compression=compression) as w:
        for topic, msgtype, t, msg in msgs:
            w.write(topic, msgtype, t, msg)
    got = []
    with AnyReader([path], default_typestore=typestore()) as r:
        for conn, t, raw in r.messages():
            got.append((conn.topic, conn.msgtype, t, r.deserialize(raw, conn.msgtype)))
    assert [(a, b, c) for a, b, c, _ in got] == [(a, b, c) for a, b, c, _ in msgs]
    for (topic, _, _, want), (_, _, _, have) in zip(msgs, got, strict=True):
        assert _plain(have) == _plain(want), topic


@pytest.mark.parametrize("compression", [None, "bz2"])
def test_bag_other_chunk_compressions(tmp_path, compression):
    msgs = _messages()[:6]
    path = tmp_path / "x.bag"
    with LogWriter(path, "bag", compression=compression) as w:
        for m in msgs:
            w.write(*m)
    with AnyReader([path], default_typestore=typestore()) as r:
        n = sum(1 for _ in r.messages())
    assert n == len(msgs)


@pytest.mark.parametrize("fmt", ["bag", "rosbag2-sqlite3", "rosbag2-mcap", "mcap"])
def test_exception_inside_writer_leaves_a_readable_log(tmp_path, fmt):
    path = _target(tmp_path, fmt)
    msgs = _messages()
    with pytest.raises(RuntimeError, match="simulated crash"), LogWriter(path, fmt) as w:
        for m in msgs[:11]:
            w.write(*m)
        raise RuntimeError("simulated crash")
    with AnyReader([path], default_typestore=typestore()) as r:
        topics = [c.topic for c, _, _ in r.messages()]
    assert len(topics) == 11
    assert topics[0] == "/tf_static"


def test_writer_refuses_existing_target_and_unknown_things(tmp_path):
    path = tmp_path / "a.mcap"
    path.write_bytes(b"keep me")
    with pytest.raises(LogWriteError, match="exists already"), LogWriter(path, "mcap"):
        pass
    assert path.read_bytes() == b"keep me"
    with pytest.raises(LogWriteError, match="unknown log format 'hdf5'"):
        LogWriter(tmp_path / "b", "hdf5")
    with pytest.raises(LogWriteError, match="compression 'bz2' not available for mcap"):
        LogWriter(tmp_path / "b.mcap", "mcap", compression="bz2")
    with (
        pytest.raises(LogWriteError, match="'/x': unknown message type foo_msgs/msg/Bar"),
        LogWriter(tmp_path / "c.mcap", "mcap") as w,
    ):
        w.write("/x", "foo_msgs/msg/Bar", 1, object())


@pytest.mark.parametrize(
    ("fmt", "compression"),
    [
        ("bag", "bz2"),
        ("rosbag2-sqlite3", "zstd"),
        ("rosbag2-sqlite3", "zstd-message"),
        ("rosbag2-mcap", None),
        ("rosbag2-mcap", "zstd-file"),
        ("mcap", "lz4"),
    ],
)
def test_round_trip_through_our_reader(tmp_path, fmt, compression):
    """The same round trip read by `ccr_replay.io`'s own source layer (detection + decode)."""
    from ccr_replay.io.source import open_source

    msgs = _messages()
    path = _target(tmp_path, fmt)
    with LogWriter(path, fmt, compression=compression) as w:
        for m in msgs:
            w.write(*m)
    src = open_source(path)
    try:
        got = [(topic, t, src.decode(topic, raw)) for topic, t, raw in src.iter_raw()]
        assert src.warnings == []
        assert {k: v.index_count for k, v in src.topics.items()} == {
            t: sum(1 for m in msgs if m[0] == t) for t in dict.fromkeys(m[0] for m in msgs)
        }
    finally:
        src.close()
    assert [(a, b) for a, b, _ in got] == [(a, c) for a, _, c, _ in msgs]
    for (topic, _, _, want), (_, _, have) in zip(msgs, got, strict=True):
        assert _plain(have) == _plain(want), topic
