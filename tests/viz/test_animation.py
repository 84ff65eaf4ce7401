"""The offline animation page: what it embeds is the run's motion, and nothing is fetched.

The geometric contracts decode the data block of the written page and map the drawn unit
shapes back into the world with an independent quaternion formula: every link must span
exactly its two polyline points, the dough disc must sit in the dough's pose with its
radius and thickness, the paddle must cover its segment, and so on.
"""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tosscatch.errors import VizError
from tosscatch.viz.animation import decode_page_data, render_html, write_animation
from tosscatch.viz.scene import (
    PADDLE_KEYS,
    PIZZA_KEYS,
    quaternions_from_rotations,
    sample_frames,
    scene_from_run,
    segment_frames,
)

F32_TOL = 2e-6  # [m] float32 rounding of coordinates of order 1 m


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit quaternions (x, y, z, w); written out, not via SciPy."""
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def local_to_world(block: np.ndarray, p_local: np.ndarray) -> np.ndarray:
    """World points of a local point under frames (F, 11): p + R(q) (s * p_local)."""
    R = quat_to_matrix(block[:, 3:7])
    return block[:, 0:3] + np.einsum("fij,fj->fi", R, block[:, 7:10] * p_local)


def node_frames(data, path: str) -> np.ndarray:
    return data["frames"][:, data["nodes"].index("/meshcat/tosscatch/" + path)].astype(np.float64)


@pytest.fixture(scope="module")
def pages(tmp_path_factory, make_trajectories, run_writer):
    """scenario -> (page text, decoded data, trajectories)."""
    out = {}
    for name in ("pizza", "paddle"):
        traj = make_trajectories(name)
        run = run_writer(tmp_path_factory.mktemp(name), name, traj)
        page = write_animation(run).read_text(encoding="utf-8")
        out[name] = (page, decode_page_data(page), traj)
    return out


# --- self-contained and offline -------------------------------------------------------------


@pytest.mark.parametrize("scenario", ["pizza", "paddle"])
def test_page_loads_nothing_from_outside(pages, scenario):
    page, _, _ = pages[scenario]
    assert page.startswith("<!DOCTYPE html>")
    # No element attribute or stylesheet rule that would fetch anything.
    assert (
        re.search(
            r"<(script|link|img|iframe|source|video|audio)\b[^>]*\b(src|href)\s*=", page, re.I
        )
        is None
    )
    assert re.search(r"@import|url\(\s*['\"]?(https?:|//)", page, re.I) is None
    assert "fetch(" not in page.split('id="tc-data"')[1]  # the data block is not fetched
    # meshcat's viewer is inlined, and the page stays small.
    assert "MeshCat" in page and "handle_command_bytearray" in page
    assert len(page.encode()) < 1_500_000


@pytest.mark.parametrize("scenario", ["pizza", "paddle"])
def test_controls_have_stable_ids(pages, scenario):
    page, data, _ = pages[scenario]
    for element_id in ("tc-play", "tc-slider", "tc-speed", "tc-loop", "tc-time", "tc-phase"):
        assert f'id="{element_id}"' in page
    assert "window.tosscatchPlayer" in page
    assert f'<option value="{data["speed"]:g}" selected>' in page


def test_commands_are_meshcat_messages(pages):
    import umsgpack

    _, data, _ = pages["pizza"]
    decoded = [umsgpack.unpackb(base64.b64decode(c)) for c in data["commands"]]
    kinds = {d["type"] for d in decoded}
    assert kinds <= {"set_object", "set_transform", "set_property"}
    scene_paths = [d["path"] for d in decoded if d["type"] == "set_object"]
    assert all(p.startswith("/meshcat/tosscatch/") for p in scene_paths)
    # Every animated node with a shape is created; the disc is a child of the dough.
    for node in data["nodes"]:
        if not node.endswith("/dough"):
            assert node in scene_paths
    assert "/meshcat/tosscatch/dough/disc" in scene_paths
    # uuids come from paths (no host or time information), so rebuilding gives the same page.
    uuids = [d["object"]["object"]["uuid"] for d in decoded if d["type"] == "set_object"]
    assert all(u.startswith("tosscatch:") for u in uuids)


def test_rebuild_is_reproducible(synthetic_run):
    run = synthetic_run("paddle")
    first = write_animation(run).read_bytes()
    second = write_animation(run).read_bytes()
    assert first == second


# --- the embedded motion is the run's motion ------------------------------------------------


def test_pizza_links_span_the_arm_polyline(pages):
    _, data, traj = pages["pizza"]
    idx = _sample_index(data, traj)
    arm = traj["arm_points_world"][idx]
    for j in range(arm.shape[1] - 1):
        block = node_frames(data, f"arm/link_{j}")
        lengths = np.linalg.norm(arm[:, j + 1] - arm[:, j], axis=1)
        shown = lengths > 1e-9
        np.testing.assert_array_equal(block[:, 10] > 0.5, shown)
        for end, p in ((-0.5, arm[:, j]), (0.5, arm[:, j + 1])):
            world = local_to_world(block, np.array([0.0, end, 0.0]))
            np.testing.assert_allclose(world[shown], p[shown], atol=F32_TOL)
    for j in range(arm.shape[1]):
        np.testing.assert_allclose(
            node_frames(data, f"arm/joint_{j}")[:, 0:3], arm[:, j], atol=F32_TOL
        )


def test_pizza_dough_disc_has_the_run_pose_radius_and_thickness(pages):
    _, data, traj = pages["pizza"]
    idx = _sample_index(data, traj)
    block = node_frames(data, "dough")
    T = traj["T_world_dough"][idx]
    np.testing.assert_allclose(block[:, 0:3], T[:, :3, 3], atol=F32_TOL)
    np.testing.assert_allclose(quat_to_matrix(block[:, 3:7]), T[:, :3, :3], atol=1e-6)
    r, h = traj["dough_radius"][idx], traj["dough_thickness"][idx]
    np.testing.assert_allclose(block[:, 7:10], np.stack([r, r, h], 1), rtol=1e-6)
    # A point on the rim along body x lands at radius r from the centre, in the disc plane.
    rim = local_to_world(block, np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(np.linalg.norm(rim - T[:, :3, 3], axis=1), r, atol=F32_TOL)
    np.testing.assert_allclose(
        np.einsum("fi,fi->f", rim - T[:, :3, 3], T[:, :3, 2]), 0.0, atol=F32_TOL
    )
    # The dough spins: its orientation changes during the flight.
    flight = np.asarray(data["phase"]) == 1
    angles = np.arccos(
        np.clip(
            np.abs(np.einsum("fi,fi->f", block[flight][1:, 3:7], block[flight][:-1, 3:7])), 0, 1
        )
    )
    assert np.all(angles > 0.0)


def test_pizza_fingers_tool_and_phase(pages):
    _, data, traj = pages["pizza"]
    idx = _sample_index(data, traj)
    tool = traj["arm_points_world"][idx, -1]
    for j in range(traj["finger_points_world"].shape[1]):
        block = node_frames(data, f"fingers/finger_{j}")
        np.testing.assert_allclose(
            local_to_world(block, np.array([0, -0.5, 0])), tool, atol=F32_TOL
        )
        tip = traj["finger_points_world"][idx, j]
        np.testing.assert_allclose(local_to_world(block, np.array([0, 0.5, 0])), tip, atol=F32_TOL)
    T_tool = traj["T_world_tool"][idx]
    block = node_frames(data, "tool")
    np.testing.assert_allclose(quat_to_matrix(block[:, 3:7]), T_tool[:, :3, :3], atol=1e-6)
    np.testing.assert_array_equal(data["phase"], traj["phase"][idx])
    assert data["phase_names"] == ["toss", "flight", "catch done", "absorb"]


def test_paddle_scene_covers_its_segments(pages):
    _, data, traj = pages["paddle"]
    idx = _sample_index(data, traj)
    seg = traj["paddle_segment_world"][idx]
    block = node_frames(data, "paddle")
    np.testing.assert_allclose(
        local_to_world(block, np.array([0, -0.5, 0])), seg[:, 0], atol=F32_TOL
    )
    np.testing.assert_allclose(
        local_to_world(block, np.array([0, 0.5, 0])), seg[:, 1], atol=F32_TOL
    )
    # The blade's wide side (local z) is the normal of the motion plane (world y).
    z_axis = quat_to_matrix(block[:, 3:7])[:, :, 2]
    np.testing.assert_allclose(np.abs(z_axis[:, 1]), 1.0, atol=1e-6)
    bar = node_frames(data, "virtual_joint/bar")
    np.testing.assert_allclose(
        local_to_world(bar, np.array([0, 0.5, 0])), traj["ee_world"][idx], atol=F32_TOL
    )
    np.testing.assert_allclose(
        node_frames(data, "ball")[:, 0:3], traj["ball_world"][idx], atol=F32_TOL
    )
    arm = traj["arm_points_world"][idx]
    for j in range(2):
        link = node_frames(data, f"arm/link_{j}")
        np.testing.assert_allclose(
            local_to_world(link, np.array([0, 0.5, 0])), arm[:, j + 1], atol=F32_TOL
        )
    assert data["phase"] is None


def test_quaternions_are_unit_and_sign_continuous(pages):
    for _, data, _ in pages.values():
        q = data["frames"][:, :, 3:7].astype(np.float64)
        np.testing.assert_allclose(np.linalg.norm(q, axis=2), 1.0, atol=1e-6)
        assert np.all(np.einsum("fni,fni->fn", q[1:], q[:-1]) >= -1e-6)


def _sample_index(data, traj) -> np.ndarray:
    """Frame -> sample index, recovered from the frame times (each is a run sample time)."""
    t = traj["t"]
    idx = np.searchsorted(t, np.asarray(data["times"]) - 1e-12)
    np.testing.assert_allclose(t[idx], data["times"], atol=1e-9)
    return idx


# --- frame selection and geometry helpers -------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(2, 3000),
    rate=st.floats(5.0, 5000.0),
    fps=st.floats(1.0, 240.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_sample_frames_is_a_uniform_subsample(n, rate, fps, seed):
    rng = np.random.default_rng(seed)
    dt = rng.uniform(0.5, 1.5, n) / rate  # jittered sampling
    t = np.concatenate(([0.0], np.cumsum(dt[1:])))
    idx = sample_frames(t, fps, max_frames=1000, min_frames=50)
    assert idx[0] == 0 and idx[-1] == n - 1
    assert np.all(np.diff(idx) > 0)
    # The grid: 1/fps apart, stretched to 50 or squeezed to 1000 points when needed.
    count = np.floor(t[-1] * fps) + 1
    spacing = t[-1] / 49 if count < 50 else t[-1] / 999 if count >= 1000 else 1.0 / fps
    # No gap is longer than a grid period plus the two samples around it.
    gaps = np.diff(t[idx])
    assert np.all(gaps <= spacing + 2.0 * dt.max() + 1e-12)
    # Never more frames than grid points (+ the last sample); every sample is kept when the
    # run is sampled more coarsely than the grid, and it is thinned when much more finely.
    assert idx.size <= min(max(count, 50), 1000) + 1
    if dt.min() > spacing:  # a sample past the last grid point may go (the last one stays)
        assert idx.size >= n - 1
    if dt.max() < 0.5 * spacing:
        assert idx.size < n


def test_sample_frames_caps_the_count():
    t = np.linspace(0.0, 200.0, 200_001)
    idx = sample_frames(t, 60.0, max_frames=500)
    assert idx.size <= 500
    assert idx[0] == 0 and idx[-1] == t.size - 1


def test_sample_frames_short_run_gets_enough_frames():
    t = np.linspace(0.0, 0.06, 61)  # 60 ms at 1 kHz: 4 frames at 60 fps
    assert sample_frames(t, 60.0, min_frames=40).size == 40
    assert sample_frames(t, 60.0, min_frames=500).size == 61  # no more frames than samples


def test_sample_frames_single_sample():
    np.testing.assert_array_equal(sample_frames(np.array([0.3])), [0])


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_segment_frames_map_the_unit_segment_onto_the_segment(seed):
    rng = np.random.default_rng(seed)
    p0, p1 = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    p1[0] = p0[0] + np.array([0.0, 0.0, 0.7])  # parallel to the hint: the fallback is used
    mid, quat, length = segment_frames(p0, p1, np.array([0.0, 0.0, 1.0]))
    R = quat_to_matrix(quat)
    np.testing.assert_allclose(
        np.einsum("fij,fkj->fik", R, R), np.tile(np.eye(3), (20, 1, 1)), atol=1e-9
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-9)
    np.testing.assert_allclose(mid + 0.5 * length[:, None] * R[:, :, 1], p1, atol=1e-9)
    np.testing.assert_allclose(mid - 0.5 * length[:, None] * R[:, :, 1], p0, atol=1e-9)


def test_quaternions_from_rotations_round_trip():
    rng = np.random.default_rng(7)
    from scipy.spatial.transform import Rotation

    R = Rotation.random(50, random_state=rng).as_matrix()
    q = quaternions_from_rotations(R)
    np.testing.assert_allclose(quat_to_matrix(q), R, atol=1e-12)
    assert np.all(np.einsum("fi,fi->f", q[1:], q[:-1]) >= 0.0)


# --- misuse is reported with the field named -------------------------------------------------


def test_unknown_scenario_is_named(synthetic_run):
    run = synthetic_run("paddle")
    summary = json.loads((run / "summary.json").read_text())
    summary["scenario"] = "juggling"
    (run / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(VizError) as err:
        write_animation(run)
    assert err.value.field == "scenario"
    assert "juggling" in str(err.value) and "pizza" in str(err.value)


def test_missing_scenario_is_named(make_trajectories):
    with pytest.raises(VizError) as err:
        scene_from_run(make_trajectories("paddle"), {})
    assert err.value.field == "scenario"


@pytest.mark.parametrize(
    ("scenario", "key"),
    [("pizza", k) for k in PIZZA_KEYS] + [("toss", "phase")] + [("paddle", k) for k in PADDLE_KEYS],
)
def test_missing_key_is_named(tmp_path, make_trajectories, run_writer, scenario, key):
    traj = make_trajectories(scenario, rate_hz=100.0)
    del traj[key]
    run = run_writer(tmp_path / "run", scenario, traj)
    with pytest.raises(VizError) as err:
        write_animation(run)
    assert err.value.field == key
    assert not (run / "animation.html").exists()


@pytest.mark.parametrize(
    ("key", "bad"),
    [
        ("arm_points_world", lambda a: a[:, :, :2]),
        ("T_world_dough", lambda a: a[:-1]),
        ("dough_radius", lambda a: -a),
        ("dough_thickness", lambda a: -a),
        ("t", lambda a: a[::-1]),
        ("finger_points_world", lambda a: np.where(a > 0.5, np.nan, a)),
        ("dough_path_predicted", lambda a: a[:, :2]),
    ],
)
def test_malformed_key_is_named(make_trajectories, key, bad):
    traj = make_trajectories("pizza", rate_hz=100.0)
    traj[key] = bad(traj[key])
    with pytest.raises(VizError) as err:
        scene_from_run(traj, {"scenario": "pizza"})
    assert err.value.field == key


def test_optional_pizza_keys_may_be_absent(make_trajectories):
    traj = make_trajectories("pizza", rate_hz=200.0)
    for key in ("dough_path_predicted", "tool_path_planned", "T_world_tool_catch"):
        del traj[key]
    traj["phase"][:] = 0  # a toss-only run: no flight samples, no flight path
    scene = scene_from_run(traj, {"scenario": "toss"})
    labels = [label for label, _ in scene.legend]
    assert "catch pose" not in labels and "flight path, actual" not in labels
    assert render_html(scene).count("tosscatch:") > 0


@pytest.mark.parametrize("missing", ["summary.json", "trajectories.npz"])
def test_missing_files_are_named(synthetic_run, missing):
    run = synthetic_run("pizza")
    (run / missing).unlink()
    with pytest.raises(VizError) as err:
        write_animation(run)
    assert err.value.field == missing


def test_not_a_folder(tmp_path):
    with pytest.raises(VizError) as err:
        write_animation(tmp_path / "nope")
    assert err.value.field == "RUN_DIR"


def test_corrupt_files(synthetic_run):
    run = synthetic_run("pizza")
    (run / "trajectories.npz").write_bytes(b"not a zip")
    with pytest.raises(VizError) as err:
        write_animation(run)
    assert err.value.field == "trajectories.npz"
    (run / "summary.json").write_text("{")
    with pytest.raises(VizError) as err:
        write_animation(run)
    assert err.value.field == "summary.json"


# --- integration with run folders and the command line ---------------------------------------


def test_write_run_builds_the_animation(tmp_path, make_trajectories):
    from tosscatch.io.run_folder import write_run

    out = write_run(
        tmp_path / "paddle_run",
        scenario="paddle",
        summary={"status": "ok"},
        trajectories=make_trajectories("paddle", rate_hz=200.0),
    )
    summary = json.loads((out / "summary.json").read_text())
    assert "animation_error" not in summary
    data = decode_page_data((out / "animation.html").read_text(encoding="utf-8"))
    assert data["scenario"] == "paddle"


def test_cli_animate(synthetic_run, make_trajectories, capsys):
    from tosscatch.cli import main

    run = synthetic_run("toss", make_trajectories("toss", rate_hz=500.0, duration=6.0))
    assert main(["animate", str(run), "--fps", "30"]) == 0
    printed = Path(capsys.readouterr().out.strip())
    assert printed == run / "animation.html" and printed.is_file()
    times = np.asarray(decode_page_data(printed.read_text(encoding="utf-8"))["times"])
    assert 181 <= times.size <= 182  # 6 s at 30 frames per second of simulated time
    np.testing.assert_allclose(np.diff(times)[:-1], 1.0 / 30.0, atol=1.0 / 500.0)


@pytest.mark.parametrize("make", ["missing", "empty"])
def test_cli_animate_rejects_non_run_folders(tmp_path, capsys, make):
    from tosscatch.cli import main

    target = tmp_path / "x"
    if make == "empty":
        target.mkdir()
    assert main(["animate", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err


def test_cli_animate_rejects_a_bad_frame_rate(synthetic_run, capsys):
    from tosscatch.cli import main

    assert main(["animate", str(synthetic_run("paddle")), "--fps", "0"]) == 2
    assert capsys.readouterr().err.startswith("error: --fps: ")


def test_cli_animate_honours_an_explicit_rate_on_a_short_run(
    synthetic_run, make_trajectories, capsys
):
    from tosscatch.cli import main

    run = synthetic_run("paddle", make_trajectories("paddle", rate_hz=1000.0, duration=0.6))
    page = run / "animation.html"

    def frame_times(*fps: str) -> np.ndarray:
        assert main(["animate", str(run), *fps]) == 0
        capsys.readouterr()
        return np.asarray(decode_page_data(page.read_text(encoding="utf-8"))["times"])

    default = frame_times()
    assert default.size == 120  # no rate given: a short run is raised to 120 frames
    default_bytes = page.read_bytes()
    for fps in (10.0, 25.0):
        times = frame_times("--fps", str(fps))
        duration = times[-1] - times[0]
        # one frame per 1/fps of simulated time, plus the first (and the last sample)
        assert int(np.floor(duration * fps)) + 1 <= times.size <= int(np.floor(duration * fps)) + 2
        np.testing.assert_allclose(np.diff(times)[:-1], 1.0 / fps, atol=1e-3)
        assert page.read_bytes() != default_bytes


def _with_absorb_keys(traj: dict, ticks: int = 301) -> dict:
    """The run held on for 0.3 s after its end: the hand lowers 5 cm, the dough spins down."""
    t_end = float(traj["t"][-1])
    t_a = t_end + np.linspace(0.0, 0.3, ticks)
    s = (t_a - t_end) / 0.3
    T_tool = np.repeat(traj["T_world_tool"][-1:], ticks, axis=0)
    T_tool[:, 2, 3] -= 0.05 * s
    T_dough = np.repeat(traj["T_world_dough"][-1:], ticks, axis=0)
    T_dough[:, 2, 3] -= 0.05 * s
    yaw = 10.0 * 0.3 * (s - 0.5 * s**2)  # 10 rad/s to rest
    c, si = np.cos(yaw), np.sin(yaw)
    Rz = np.zeros((ticks, 3, 3))
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = c, -si, si, c, 1.0
    T_dough[:, :3, :3] = T_dough[:, :3, :3] @ Rz
    lower = np.array([0.0, 0.0, 1.0])[None, None, :] * (0.05 * s)[:, None, None]
    out = dict(traj)
    out.update(
        absorb_t=t_a,
        absorb_T_world_tool=T_tool,
        absorb_T_world_tool_planned=T_tool,
        absorb_T_world_dough=T_dough,
        absorb_arm_points_world=traj["arm_points_world"][-1:] - lower,
        absorb_finger_points_world=traj["finger_points_world"][-1:] - lower,
    )
    return out


def test_the_animation_shows_the_absorb_to_the_runs_end(make_trajectories):
    traj = _with_absorb_keys(make_trajectories("pizza", rate_hz=200.0))
    scene = scene_from_run(traj, {"scenario": "pizza"})
    assert scene.times[-1] == pytest.approx(traj["absorb_t"][-1])
    assert scene.phase_names[3] == "absorb"
    held = scene.phase == 3
    assert held.sum() >= 10  # the absorb's 0.3 s has frames of its own
    dough = next(node for node in scene.animated if node.path == "dough")
    idx = np.searchsorted(traj["absorb_t"], scene.times[held])
    np.testing.assert_allclose(dough.position[held], traj["absorb_T_world_dough"][idx, :3, 3])
    # on the hand: the dough's offset from the tool is the one at contact throughout
    tool = next(node for node in scene.animated if node.path == "tool")
    gap = dough.position[held] - tool.position[held]
    np.testing.assert_allclose(gap - gap[0], 0.0, atol=1e-12)
    # it spins down: the frames' rotation angles shrink along the absorb
    q = dough.quaternion[held]
    steps = 2.0 * np.arccos(np.clip(np.abs(np.einsum("fi,fi->f", q[1:], q[:-1])), 0.0, 1.0))
    assert steps[-1] < 0.2 * steps[0]
    tip = next(node for node in scene.animated if node.path == "fingers/tip_0")
    np.testing.assert_allclose(tip.position[held], traj["absorb_finger_points_world"][idx, 0])


def test_an_absorb_that_does_not_start_at_the_runs_end_is_named(make_trajectories):
    traj = _with_absorb_keys(make_trajectories("pizza", rate_hz=200.0))
    traj["absorb_t"] = traj["absorb_t"] - 0.1
    with pytest.raises(VizError) as err:
        scene_from_run(traj, {"scenario": "pizza"})
    assert err.value.field == "absorb_t"
    traj = _with_absorb_keys(make_trajectories("pizza", rate_hz=200.0))
    traj["absorb_T_world_dough"] = traj["absorb_T_world_dough"][:-1]
    with pytest.raises(VizError) as err:
        scene_from_run(traj, {"scenario": "pizza"})
    assert err.value.field == "absorb_T_world_dough"
