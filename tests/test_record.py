"""ROS 2 bags of episodes (reasonnav.record), read back by independent readers (mcap's, rosbags')."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import cv2
import numpy as np
import pytest

from reasonnav.episode import EpisodeConfig, EpisodeConfigError, run_episode
from reasonnav.errors import is_user_error
from reasonnav.record import TOPICS, BagSink, RecordError

SHORT = 25.0  # robot seconds: the hospital start asks person_0 (a decision and speech) within this


def _read_mcap(path: Path) -> tuple[Counter[str], dict[str, list[object]], dict[str, str]]:
    """Every message of an MCAP file decoded by mcap's own ROS 2 decoder (not reasonnav's writer)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    counts: Counter[str] = Counter()
    msgs: dict[str, list[object]] = {}
    types: dict[str, str] = {}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, _message, msg in reader.iter_decoded_messages():
            counts[channel.topic] += 1
            msgs.setdefault(channel.topic, []).append(msg)
            types[channel.topic] = schema.name
    return counts, msgs, types


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object, tuple[object, ...]]:
    out = tmp_path_factory.mktemp("rec") / "ep"
    res = run_episode(EpisodeConfig(world="hospital", goal="3027", time_limit=SHORT, out_dir=out, record="bag",
                                    progress=False))
    return out, res, _read_mcap(out / "bag" / "bag.mcap")


def test_bag_has_every_topic_with_the_log_counts(recorded: tuple[Path, object, tuple[object, ...]]) -> None:
    out, res, (counts, msgs, types) = recorded
    assert res.recording["bag"] == str(out / "bag") and res.recording["errors"] == []
    print(dict(counts))
    missing = set(TOPICS) - {"/plan"} - set(counts)  # /plan only while the base drives
    assert not missing, f"topics without messages: {missing}"
    assert all(types[t] == TOPICS[t] for t in counts)
    log = [json.loads(line) for line in (out / "episode.jsonl").read_text().splitlines()]
    kinds = Counter(r["kind"] for r in log)
    assert counts["/decisions"] == kinds["decision"] >= 1
    assert counts["/decision_map"] == kinds["decision"]
    assert counts["/speech"] == kinds["dialogue"] >= 1
    assert counts["/episode/log"] == len(log) - kinds["recording"]  # the summary is written after the bag closed
    # Rates: camera at its 5 Hz stream rate, lidar at 10 Hz, the map at 0.2 Hz, odom at 10 Hz.
    assert 4.5 * SHORT <= counts["/camera/image_raw/compressed"] <= 5 * SHORT + 2
    assert counts["/camera/camera_info"] == counts["/camera/image_raw/compressed"]
    assert 9 * SHORT <= counts["/scan"] <= 10 * SHORT + 2
    assert 2 <= counts["/map"] <= SHORT / 5 + 2  # every 5 s, as slam_toolbox, plus the last map
    assert counts["/odom"] == counts["/ground_truth/pose"] >= 9 * SHORT
    transforms = Counter(t.child_frame_id for m in msgs["/tf"] for t in m.transforms)
    assert transforms == {"base_link": counts["/odom"], "camera_optical": counts["/camera/image_raw/compressed"]}
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs["/camera/camera_info"]]
    assert stamps == [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs["/camera/image_raw/compressed"]]
    assert counts["/tf_static"] == 1
    assert counts["/tree"] >= SHORT / 5  # at least one snapshot every 5 s


def test_bag_messages_decode_to_what_the_robot_saw(recorded: tuple[Path, object, tuple[object, ...]]) -> None:
    _, _, (_, msgs, _) = recorded
    img = msgs["/camera/image_raw/compressed"][-1]
    assert img.format == "jpeg"
    frame = cv2.imdecode(np.frombuffer(bytes(img.data), np.uint8), cv2.IMREAD_COLOR)
    info = msgs["/camera/camera_info"][-1]
    assert frame.shape == (info.height, info.width, 3) == (120, 160, 3)  # the default detection stream
    assert frame.std() > 5  # a rendered corridor, not a blank image
    scan = msgs["/scan"][-1]
    assert len(scan.ranges) == 360 and scan.header.frame_id == "base_link"
    grid = msgs["/map"][-1]
    data = np.asarray(grid.data, dtype=np.int8).reshape(grid.info.height, grid.info.width)
    free, occupied = ((data >= 0) & (data < 25)).sum(), (data >= 65).sum()
    assert free > 1000 and occupied > 100, (free, occupied)  # the robot's own map: free space and walls
    assert (data[0] >= 0).any() and (data[-1] >= 0).any() and (data[:, 0] >= 0).any()  # cropped to known cells
    dec = json.loads(msgs["/decisions"][0].data)
    assert dec["landmark"] and dec["reasoning"] and dec["backend"] == "offline"
    dmap = msgs["/decision_map"][0]
    assert dmap.format == "png" and bytes(dmap.data[:4]) == b"\x89PNG"
    texts = [m.text for arr in msgs["/landmarks"] for m in arr.markers if m.text]
    assert any(t.startswith("person_0") for t in texts) and any(t.startswith("door_") for t in texts)
    last = msgs["/landmarks"][-1].markers
    assert last[0].action == 3  # DELETEALL first: landmarks that are gone disappear
    spheres = {m.ns: len(m.points) for m in last if m.type == 7}  # SPHERE_LIST per category (visited apart)
    assert spheres.get("frontier", 0) > 0 and spheres.get("person_visited", 0) + spheres.get("person", 0) >= 1
    tree = msgs["/tree"][len(msgs["/tree"]) // 2].data
    assert "ReasonNav" in tree and "EpisodeGuard" in tree
    speech = msgs["/speech"][0].data
    assert speech.startswith("robot: ") and "3027" in speech
    odom, truth = msgs["/odom"][-1], msgs["/ground_truth/pose"][-1]
    assert abs(odom.pose.pose.position.x - truth.pose.position.x) < 0.5


def test_rosbags_reads_the_bag_folder_and_its_metadata(recorded: tuple[Path, object, tuple[object, ...]]) -> None:
    """rosbag2's folder layout (metadata.yaml + .mcap), as `ros2 bag info` reads it."""
    from rosbags.highlevel import AnyReader

    out, _, (counts, _, _) = recorded
    with AnyReader([out / "bag"]) as reader:
        meta = {c.topic: c.msgcount for c in reader.connections}
        assert meta == dict(counts)
        conn = next(c for c in reader.connections if c.topic == "/odom")
        _, _, raw = next(reader.messages(connections=[conn]))
        assert reader.deserialize(raw, conn.msgtype).child_frame_id == "base_link"
    metadata = (out / "bag" / "metadata.yaml").read_text()
    assert "storage_identifier: mcap" in metadata


def test_an_existing_bag_folder_is_a_user_error(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    with pytest.raises(RecordError, match="exists already") as err:
        BagSink(tmp_path / "bag")
    assert is_user_error(err.value)


def test_unknown_record_mode_is_refused() -> None:
    with pytest.raises(EpisodeConfigError, match="record must be"):
        EpisodeConfig(record="tape")
    cli = subprocess.run([sys.executable, "-m", "reasonnav.cli", "run", "--record", "tape"], capture_output=True,
                         text=True, timeout=60)
    assert cli.returncode == 2 and "invalid choice" in cli.stderr and "Traceback" not in cli.stderr


def test_failures_mode_keeps_the_bag_of_a_failed_episode_only(tmp_path: Path) -> None:
    failed = run_episode(EpisodeConfig(world="hospital", goal="3027", time_limit=3.0, out_dir=tmp_path / "f",
                                       record="failures", progress=False))
    assert not failed.success and (tmp_path / "f" / "bag" / "bag.mcap").is_file()
    ok = run_episode(EpisodeConfig(world="small", goal="103", time_limit=300.0, out_dir=tmp_path / "s",
                                   record="failures", progress=False))
    assert ok.success, ok.failure_reason
    assert not (tmp_path / "s" / "bag").exists() and ok.recording["kept"] is False
    assert ok.recording["messages"] > 0


@pytest.mark.slow
def test_hospital_demo_bag(tmp_path: Path) -> None:
    """The whole `make demo` episode recorded; every topic read back with the log's counts."""
    res = run_episode(EpisodeConfig(world="hospital", goal="3027", out_dir=tmp_path / "demo", record="bag",
                                    progress=False))
    assert res.success
    counts, _, _ = _read_mcap(tmp_path / "demo" / "bag" / "bag.mcap")
    print(dict(counts))
    assert set(counts) == set(TOPICS)
    log = [json.loads(line) for line in (tmp_path / "demo" / "episode.jsonl").read_text().splitlines()]
    kinds = Counter(r["kind"] for r in log)
    assert counts["/decisions"] == kinds["decision"] == res.decisions
    assert counts["/speech"] == kinds["dialogue"]
    assert 4.5 * res.duration <= counts["/camera/image_raw/compressed"] <= 5 * res.duration + 2
