"""Reading: lazy frames in every encoding, clocks, duplicates, NaN, multi-file and
metadata-less rosbag2, logs written by other tools (rosbags', mcap's and mcap-ros2's writers),
index cross-checks, format detection from content."""

from __future__ import annotations

import json
import shutil
import types

import cv2
import numpy as np
import pytest
from io_builders import (
    Q_SIM_0,
    camera_info_msg,
    compressed_msg,
    image_msg,
    make_image,
    pose_stamped,
    wrench_stamped,
    write_sim_log,
)
from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Ros2Writer
from ruamel.yaml import YAML

from ccr_replay.io import (
    BadSampleError,
    LogWriter,
    UnknownFormatError,
    detect_format,
    open_log,
    ros1_typestore,
    typestore,
)

POSE = "geometry_msgs/msg/PoseStamped"
WRENCH = "geometry_msgs/msg/WrenchStamped"


def _profile(tmp_path, **topics):
    body = "\n".join(f'{k} = "{v}"' for k, v in topics.items())
    p = tmp_path / "p.toml"
    p.write_text(f'name = "test"\n[topics]\n{body}\n')
    return p


@pytest.mark.parametrize(
    ("msgtype", "encoding"),
    [
        ("Image", "bgr8"),
        ("Image", "rgb8"),
        ("Image", "mono8"),
        ("CompressedImage", "png"),
        ("CompressedImage", "jpeg"),
    ],
)
def test_frames_decode_lazily_to_bgr(tmp_path, msgtype, encoding):
    img = make_image(80, 60, seed=3)

    def extra(w, k, t):
        if k % 10 == 0:
            if msgtype == "Image":
                w.write("/cam", "sensor_msgs/msg/Image", t, image_msg(t, img, encoding))
            else:
                w.write(
                    "/cam", "sensor_msgs/msg/CompressedImage", t, compressed_msg(t, img, encoding)
                )

    p = write_sim_log(tmp_path / "f.mcap", images=False, extra=extra)
    with open_log(p, _profile(tmp_path, image="/cam")) as log:
        frames = log.frames()
        assert isinstance(frames, types.GeneratorType)  # lazy: nothing read yet
        got = list(frames)
        assert [f.index for f in got] == [0, 1, 2, 3]
        assert got[1].t == pytest.approx(1.05)
        out = got[2].image()
    assert out.dtype == np.uint8 and out.shape == (60, 80, 3)
    if encoding == "mono8":
        gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        assert np.array_equal(out, np.dstack([gray] * 3))
    elif encoding == "jpeg":
        # lossy: OpenCV's default JPEG quality 95 on a smooth test picture stays within a few
        # grey levels on average (measured ~1); 4 leaves room and still catches a channel swap
        # (which would differ by ~100 levels).
        assert np.abs(out.astype(int) - img.astype(int)).mean() < 4
    else:
        assert np.array_equal(out, img)


def test_header_and_log_clocks_and_backwards_stamps(tmp_path):
    p = tmp_path / "clock.mcap"
    stamps = [1.000, 1.010, 1.005, 1.020]  # one step backwards by 5 ms
    with LogWriter(p, "mcap") as w:
        for k, st in enumerate(stamps):
            t_log = 5_000_000_000 + k * 10_000_000
            w.write(
                "/ccr/ee_pose", POSE, t_log, pose_stamped(int(st * 1e9), 0.1 * k, 0, 0, Q_SIM_0)
            )
            w.write("/ccr/ft_wrench", WRENCH, t_log, wrench_stamped(int(st * 1e9)))
    with open_log(p, "sim", clock="header") as log:
        df = log.hand_pose()
        warn = log.warnings
        info = log.info()
    assert df.t.tolist() == pytest.approx(sorted(stamps), abs=1e-9)
    assert df.x_h.tolist() == pytest.approx([0.0, 0.2, 0.1, 0.3], abs=1e-12)  # re-sorted
    assert any("backwards 1 times" in w and "0.005000" in w for w in warn)
    pose_info = next(t for t in info.topics if t.name == "/ccr/ee_pose")
    assert pose_info.backwards == 1 and pose_info.worst_backwards_s == pytest.approx(0.005)
    with open_log(p, "sim", clock="log") as log:
        assert log.hand_pose().t.tolist() == pytest.approx([5.0, 5.01, 5.02, 5.03], abs=1e-9)


def test_duplicates_dropped_and_nan_samples(tmp_path):
    p = tmp_path / "dup.mcap"
    with LogWriter(p, "mcap") as w:
        for k in range(6):
            t = 1_000_000_000 + k * 5_000_000
            w.write("/ccr/ee_pose", POSE, t, pose_stamped(t, 0, 0, 0, Q_SIM_0))
            f = (float("nan"), 0.0, 0.0) if k == 3 else (-1.0, 0.0, 0.0)
            msg = wrench_stamped(t, f)
            w.write("/ccr/ft_wrench", WRENCH, t, msg)
            if k == 1:
                w.write("/ccr/ft_wrench", WRENCH, t, msg)  # recorder duplicate
    with open_log(p, "sim") as log:
        wr = log.wrench()
        warn = log.warnings
    assert len(wr) == 5  # 7 messages - 1 duplicate - 1 NaN
    assert np.isfinite(wr.to_numpy()).all()
    assert any("dropped 1 duplicated messages" in w for w in warn)
    assert any("dropped 1 of 6 wrench samples with NaN/inf" in w for w in warn)

    q = tmp_path / "allnan.mcap"
    with LogWriter(q, "mcap") as w:
        w.write("/ccr/ee_pose", POSE, 1, pose_stamped(1, 0, 0, 0, Q_SIM_0))
        w.write("/ccr/ft_wrench", WRENCH, 1, wrench_stamped(1, (float("inf"), 0, 0)))
    with open_log(q, "sim") as log, pytest.raises(BadSampleError, match="ft_wrench"):
        log.wrench()


def _rosbags_bag(path, k0, n, plugin=StoragePlugin.SQLITE3):
    """A rosbag2 written with rosbags' own writer (not ours)."""
    ts = typestore()
    with Ros2Writer(path, version=9, storage_plugin=plugin) as w:
        cp = w.add_connection("/ccr/ee_pose", POSE, typestore=ts)
        cw = w.add_connection("/ccr/ft_wrench", WRENCH, typestore=ts)
        for k in range(k0, k0 + n):
            t = 1_000_000_000 + k * 5_000_000
            w.write(cp, t, ts.serialize_cdr(pose_stamped(t, 0.01 * k, 0, 0, Q_SIM_0), POSE))
            w.write(cw, t, ts.serialize_cdr(wrench_stamped(t, (-2.0, 0, 0)), WRENCH))


def _multi_file_bag(tmp_path, plugin, suffix):
    """Two rosbags-written bags merged into one rosbag2 with two storage files."""
    _rosbags_bag(tmp_path / "a", 0, 10, plugin)
    _rosbags_bag(tmp_path / "b", 10, 15, plugin)
    multi = tmp_path / "multi"
    multi.mkdir()
    shutil.copy(next((tmp_path / "a").glob(f"*{suffix}")), multi / f"multi_0{suffix}")
    shutil.copy(next((tmp_path / "b").glob(f"*{suffix}")), multi / f"multi_1{suffix}")
    yaml = YAML(typ="safe")
    meta = yaml.load((tmp_path / "a" / "metadata.yaml").read_text())
    mb = yaml.load((tmp_path / "b" / "metadata.yaml").read_text())
    info, info_b = meta["rosbag2_bagfile_information"], mb["rosbag2_bagfile_information"]
    info["relative_file_paths"] = [f"multi_0{suffix}", f"multi_1{suffix}"]
    info["files"][0]["path"] = f"multi_0{suffix}"
    info_b["files"][0]["path"] = f"multi_1{suffix}"
    info["files"].append(info_b["files"][0])
    info["message_count"] += info_b["message_count"]
    for ta, tb in zip(
        info["topics_with_message_count"], info_b["topics_with_message_count"], strict=True
    ):
        ta["message_count"] += tb["message_count"]
    info["duration"]["nanoseconds"] = 24 * 5_000_000
    with (multi / "metadata.yaml").open("w") as fh:
        yaml.dump(meta, fh)
    return multi


@pytest.mark.parametrize(
    ("plugin", "suffix"), [(StoragePlugin.SQLITE3, ".db3"), (StoragePlugin.MCAP, ".mcap")]
)
def test_rosbag2_several_storage_files_with_and_without_metadata(tmp_path, plugin, suffix):
    multi = _multi_file_bag(tmp_path, plugin, suffix)
    assert detect_format(multi).storage_files == (
        multi / f"multi_0{suffix}",
        multi / f"multi_1{suffix}",
    )
    with open_log(multi, "sim") as log:
        pose = log.hand_pose()
        info = log.info()
        assert log.warnings == []
    assert len(pose) == 25
    assert pose.x_h.to_numpy() == pytest.approx(0.01 * np.arange(25), abs=1e-12)
    assert {t.name: t.count for t in info.topics} == {"/ccr/ee_pose": 25, "/ccr/ft_wrench": 25}
    assert all(t.index_count == 25 for t in info.topics)
    (multi / "metadata.yaml").unlink()
    with open_log(multi, "sim") as log:
        assert len(log.hand_pose()) == 25
        assert len(log.wrench()) == 25


def test_index_count_disagreement_is_reported(tmp_path):
    _rosbags_bag(tmp_path / "r", 0, 10)
    meta = tmp_path / "r" / "metadata.yaml"
    text = meta.read_text()
    yaml = YAML(typ="safe")
    data = yaml.load(text)
    data["rosbag2_bagfile_information"]["topics_with_message_count"][0]["message_count"] = 12
    with meta.open("w") as fh:
        yaml.dump(data, fh)
    with open_log(tmp_path / "r", "sim") as log:
        log.hand_pose()
        assert any("read 10 messages but the storage index says 12" in w for w in log.warnings)


def _msgdef(msgtype):
    return typestore().generate_msgdef(msgtype, ros_version=2)[0]


def test_mcap_from_mcap_ros2_writer_chunked_zstd_with_summary(tmp_path):
    from mcap_ros2.writer import Writer as Ros2McapWriter

    p = tmp_path / "other.mcap"
    with p.open("wb") as fh:
        w = Ros2McapWriter(fh, chunk_size=4096, compression=CompressionType.ZSTD)
        sp = w.register_msgdef(POSE, _msgdef(POSE))
        sw = w.register_msgdef(WRENCH, _msgdef(WRENCH))
        for k in range(50):
            t = 3_000_000_000 + k * 2_000_000
            st = {"sec": t // 10**9, "nanosec": t % 10**9}
            w.write_message(
                "/ccr/ee_pose",
                sp,
                {
                    "header": {"stamp": st, "frame_id": "base"},
                    "pose": {
                        "position": {"x": 0.1, "y": 0.0, "z": 0.01 * k},
                        "orientation": dict(zip("xyzw", Q_SIM_0, strict=True)),
                    },
                },
                log_time=t,
            )
            w.write_message(
                "/ccr/ft_wrench",
                sw,
                {
                    "header": {"stamp": st, "frame_id": "ee"},
                    "wrench": {
                        "force": {"x": -3.0, "y": 0.0, "z": 0.0},
                        "torque": {"x": 0.0, "y": 0.0, "z": 0.0},
                    },
                },
                log_time=t,
            )
        w.finish()
    with open_log(p, None) as log:
        assert log.profile.name == "sim"
        pose = log.hand_pose()
        wr = log.wrench()
        info = log.info()
    assert pose.y_h.to_numpy() == pytest.approx(0.01 * np.arange(50), abs=1e-12)
    assert wr.f_normal.to_numpy() == pytest.approx(3.0, abs=1e-12)
    assert [t.index_count for t in info.topics] == [50, 50]
    assert info.topics[0].rate_hz == pytest.approx(500.0)


@pytest.mark.parametrize("summary", [False, True])
def test_mcap_ros1msg_and_json_channels_with_and_without_summary(tmp_path, summary):
    p = tmp_path / "nosum.mcap"
    ts1 = ros1_typestore()
    opts = (
        {}
        if summary
        else {
            "index_types": IndexType.NONE,
            "use_statistics": False,
            "use_summary_offsets": False,
            "repeat_channels": False,
            "repeat_schemas": False,
        }
    )
    with p.open("wb") as fh:
        w = McapWriter(fh, chunk_size=2048, compression=CompressionType.ZSTD, **opts)
        w.start("ros1", "test")
        defs = {m: ts1.generate_msgdef(m)[0].encode() for m in (POSE, WRENCH)}
        sid = {m: w.register_schema(m.replace("/msg/", "/"), "ros1msg", d) for m, d in defs.items()}
        cp = w.register_channel("/ccr/ee_pose", "ros1", sid[POSE])
        cw = w.register_channel("/ccr/ft_wrench", "ros1", sid[WRENCH])
        cj = w.register_channel(
            "/status", "json", w.register_schema("Status", "jsonschema", b'{"type":"object"}')
        )
        from ccr_replay.io.types import to_ros1

        for k in range(20):
            t = 4_000_000_000 + k * 5_000_000
            pose = to_ros1(pose_stamped(t, 0.0, 0.0, 0.002 * k, Q_SIM_0), POSE)
            wr = to_ros1(wrench_stamped(t, (-1.5, 0.25, 0.0)), WRENCH)
            w.add_message(cp, t, bytes(ts1.serialize_ros1(pose, POSE)), t)
            w.add_message(cw, t, bytes(ts1.serialize_ros1(wr, WRENCH)), t)
            w.add_message(cj, t, json.dumps({"ok": True, "k": k}).encode(), t)
        w.finish()
    with open_log(p, "sim") as log:
        pose = log.hand_pose()
        wr = log.wrench()
        info = log.info()
        status = [log.source.decode(t, raw) for t, _, raw in log.source.iter_raw(["/status"])]
    assert pose.y_h.to_numpy() == pytest.approx(0.002 * np.arange(20), abs=1e-12)
    assert wr.f_tangent.to_numpy() == pytest.approx(-0.25, abs=1e-12)
    index = 20 if summary else None
    assert {t.name: (t.count, t.index_count) for t in info.topics} == {
        "/ccr/ee_pose": (20, index),
        "/ccr/ft_wrench": (20, index),
        "/status": (20, index),
    }
    assert type(log.source).__name__ == "McapSource"
    assert [s.k for s in status] == list(range(20))


def test_format_detected_from_content_not_suffix(tmp_path):
    bag = write_sim_log(tmp_path / "x.bag", "bag", n=5, images=False)
    disguised = tmp_path / "recording.dat"
    shutil.copy(bag, disguised)
    assert detect_format(disguised).fmt == "bag"
    with open_log(disguised, "sim") as log:
        assert len(log.hand_pose()) == 5
    m = write_sim_log(tmp_path / "y.mcap", "mcap", n=5, images=False)
    shutil.copy(m, tmp_path / "y.bag")
    assert detect_format(tmp_path / "y.bag").fmt == "mcap"
    (tmp_path / "z.mcap").write_bytes(b"PK\x03\x04 not a log at all")
    with pytest.raises(UnknownFormatError, match=r"z\.mcap: unknown log format"):
        detect_format(tmp_path / "z.mcap")


def test_camera_info_and_camera_in_plane(tmp_path):
    p = write_sim_log(tmp_path / "c.bag", "bag", n=8)
    with open_log(p, "sim") as log:
        ci = log.camera_info()
        T = log.camera_in_plane()
        frames = list(log.frames())
    want = camera_info_msg(0)
    assert (ci.width, ci.height, ci.frame_id) == (64, 48, "camera_optical")
    assert np.array_equal(ci.K, want.k.reshape(3, 3)) and np.array_equal(ci.D, want.d)
    assert np.array_equal(ci.P, want.p.reshape(3, 4))
    # base->camera_optical: t = (0.3, -1.0, 0.1), -90 deg about x_base; base->plane +90 deg.
    # Camera origin in P: (x_b, z_b, -y_b) = (0.3, 0.1, 1.0); optical z (viewing direction)
    # = R_x(-90) e_z = (0, 1, 0)_base = -z_P: the camera looks at the plane from +z_P.
    assert T[:3, 3] == pytest.approx([0.3, 0.1, 1.0], abs=1e-9)
    assert T[:3, 2] == pytest.approx([0.0, 0.0, -1.0], abs=1e-9)
    assert len(frames) == 2 and frames[0].image().shape == (48, 64, 3)


def test_export_csv_in_process(tmp_path):
    from ccr_replay.io import export_log

    p = write_sim_log(tmp_path / "e.mcap", n=12)
    with open_log(p, "sim") as log:
        files = export_log(log, tmp_path / "out", "csv")
    assert {f.name for f in files} >= {"hand_pose.csv", "wrench.csv", "oracle.csv"}
    hp = __import__("pandas").read_csv(tmp_path / "out" / "hand_pose.csv")
    assert hp.shape == (12, 4) and hp.x_h.to_numpy() == pytest.approx(0.3)
    oracle = __import__("pandas").read_csv(tmp_path / "out" / "oracle.csv")
    assert json.loads(oracle.vertices_x[0]) == [0.05, 0.15, 0.1]
    assert set(oracle.hand_mode) == {"stick"} and set(oracle.wall_left_geometry) == {"none"}


def test_pbal_tag_detections_from_a_ros1_bag(tmp_path):
    """apriltag_ros AprilTagDetectionArray (ROS 1 definition, MD5 2b6c0343… as in ROS)."""
    T = typestore().types
    p = tmp_path / "pbal.bag"
    hdr = pose_stamped(0, 0, 0, 0).header

    def detection(tag_id, x):
        pose = T["geometry_msgs/msg/PoseWithCovarianceStamped"](
            header=hdr,
            pose=T["geometry_msgs/msg/PoseWithCovariance"](
                pose=pose_stamped(0, x, 0.02, 0.6, (0.0, 0.0, 0.0, 1.0)).pose,
                covariance=np.zeros(36),
            ),
        )
        return T["apriltag_ros/msg/AprilTagDetection"](
            id=np.array([tag_id], dtype=np.int32), size=np.array([0.04]), pose=pose
        )

    with LogWriter(p, "bag") as w:
        for k in range(3):
            t = 2_000_000_000 + k * 33_000_000
            w.write(
                "/ee_pose_in_world_manipulation_from_franka_publisher",
                POSE,
                t,
                pose_stamped(t, 0, 0, 0),
            )
            w.write("/end_effector_sensor_in_end_effector_frame", WRENCH, t, wrench_stamped(t))
            arr = T["apriltag_ros/msg/AprilTagDetectionArray"](
                header=pose_stamped(t, 0, 0, 0).header,
                detections=[detection(10, 0.1 * k), detection(3, -0.05)],
            )
            w.write("/tag_detections", "apriltag_ros/msg/AprilTagDetectionArray", t, arr)
    with open_log(p, "pbal") as log:
        got = list(log.tag_detections())
        assert log.source.topics["/tag_detections"].msgtype == (
            "apriltag_ros/msg/AprilTagDetectionArray"
        )
    assert [t for t, _ in got] == pytest.approx([2.0, 2.033, 2.066])
    assert got[2][1][0] == (10, 0.04, pytest.approx((0.2, 0.02, 0.6)), (0.0, 0.0, 0.0, 1.0))
    assert [g[0] for g in got[0][1]] == [10, 3]
    with open_log(p, "pbal") as log:
        info = log.info()
    assert info.profile == "pbal"
