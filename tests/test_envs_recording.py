"""Match recording and viewing: geoms to meshcat shapes, team colours, body poses through the tree, frames and
captions, the HTML page offline and its size per frame, the cameras' framing, unwritable paths, live viewer; and,
marked browser, the page examples/match.py writes, in headless Debian chromium (both teams, the ball, the score,
the animation advancing, nothing fetched; the broadcast view framing the pitch, the ball camera, orbiting)."""

from __future__ import annotations

import base64
import re
import subprocess
import sys
import time
from pathlib import Path

import meshcat.geometry as mg
import mujoco
import numpy as np
import pytest

from envs.field import field_for_team_size
from envs.physics import pitch_scene
from envs.viewer import (
    AWAY_RED,
    BALL_ORANGE,
    FIELD_GREEN,
    HOME_BLUE,
    MatchRecorder,
    UnwritablePathError,
    check_writable,
    team_colour_map,
)
from envs.viewer.browser import VIEWPORT_PX, headless_chromium, missing_browser
from envs.viewer.camera import (
    FOLLOW_DISTANCE_M,
    FRAME_MARGIN,
    box_corners,
    broadcast_view,
    framed_half_extent_m,
    project_ndc,
)
from envs.viewer.page import CAMERA_BAR_ID, OfflineWindow, caption_overlay
from envs.viewer.recorder import moving_keys
from envs.viewer.scene import FrameClock, GeomPalette, MatchScene, body_motion, drawn_geoms, hex_colour
from envs.viewer.shapes import INFINITE_PLANE_HALF_SIZE_M, PLANE_THICKNESS_M, geom_shape
from envs.viewer.synthetic import synthetic_match
from nao_wbc.mujoco_model import floor_scene, robot_prefix

N_ROBOTS = 8
HOME = [robot_prefix(i) for i in range(N_ROBOTS // 2)]
AWAY = [robot_prefix(i) for i in range(N_ROBOTS // 2, N_ROBOTS)]
FPS = 25.0


@pytest.fixture(scope="module")
def match_model() -> mujoco.MjModel:
    return floor_scene(N_ROBOTS, balls=1).compile()


def shapes_model() -> mujoco.MjModel:
    """One body per geom type on a hinge, a welded child, a plane, an invisible geom and a collision-only copy."""
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.1])
    spec.worldbody.add_geom(name="line", type=mujoco.mjtGeom.mjGEOM_BOX, size=[1, 0.025, 0.001], rgba=[1, 1, 1, 1])
    mesh = spec.add_mesh(name="tetra")
    mesh.uservert = [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]
    arm = spec.worldbody.add_body(name="arm", pos=[0, 0, 1])
    arm.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    s = dict(pos=[0.1, 0.2, 0.3])
    arm.add_geom(name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.2, 0.3], **s)
    arm.add_geom(name="sphere", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0], **s)
    arm.add_geom(name="capsule", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.04, 0.15, 0], **s)
    arm.add_geom(name="cylinder", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.03, 0.2, 0], **s)
    arm.add_geom(name="ellipsoid", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[0.1, 0.2, 0.05], **s)
    arm.add_geom(name="mesh", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="tetra")
    arm.add_geom(name="hidden", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0], rgba=[1, 0, 0, 0])
    arm.add_geom(name="collision", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0, 0], group=3)
    hand = arm.add_body(name="hand", pos=[0, 0, 0.5])
    hand.add_geom(name="palm", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.02, 0.02])
    return spec.compile()


def geom_id(model: mujoco.MjModel, name: str) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)


def recorded(model: mujoco.MjModel, seconds: float, rate_hz: float = 100.0, **kwargs) -> MatchRecorder:
    rec = MatchRecorder(model, team_colour_map(HOME, AWAY), fps=FPS, **kwargs)
    for t, data, caption in synthetic_match(model, seconds, rate_hz):
        rec.add_frame(data, t, caption=caption)
    return rec


# --- geoms to shapes ---------------------------------------------------------------------------------------------

def test_each_geom_type_becomes_its_meshcat_shape_with_mujoco_sizes():
    m = shapes_model()
    box, pose = geom_shape(m, geom_id(m, "box"))
    assert isinstance(box, mg.Box) and np.allclose(box.lengths, [0.2, 0.4, 0.6])  # MuJoCo sizes are half extents
    assert np.allclose(pose[:3, 3], [0.1, 0.2, 0.3])
    assert geom_shape(m, geom_id(m, "sphere"))[0].radius == pytest.approx(0.05)
    assert np.allclose(geom_shape(m, geom_id(m, "ellipsoid"))[0].radii, [0.1, 0.2, 0.05])
    tetra, _ = geom_shape(m, geom_id(m, "mesh"))
    assert isinstance(tetra, mg.TriangularMeshGeometry) and tetra.faces.shape == (4, 3)


def test_capsule_mesh_is_a_capsule_along_z():
    m = shapes_model()
    capsule, _ = geom_shape(m, geom_id(m, "capsule"))
    v = capsule.vertices
    radius, half = 0.04, 0.15
    nearest_on_axis = np.clip(v[:, 2], -half, half)
    dist = np.hypot(np.hypot(v[:, 0], v[:, 1]), v[:, 2] - nearest_on_axis)
    assert np.allclose(dist, radius, atol=1e-6)
    assert v[:, 2].max() == pytest.approx(half + radius) and v[:, 2].min() == pytest.approx(-half - radius)
    a, b, c = (v[capsule.faces[:, k]] for k in range(3))
    normals = np.cross(b - a, c - a)
    centres = (a + b + c) / 3
    big = np.linalg.norm(normals, axis=1) > 1e-12  # the poles' degenerate triangles aside
    assert np.all(np.einsum("ij,ij->i", normals[big], centres[big]) > 0)  # wound outwards


def test_cylinder_is_turned_from_threejs_y_to_mujoco_z():
    m = shapes_model()
    cyl, pose = geom_shape(m, geom_id(m, "cylinder"))
    assert cyl.height == pytest.approx(0.4) and cyl.radiusTop == pytest.approx(0.03)
    assert np.allclose(pose[:3, :3] @ [0, 1, 0], [0, 0, 1])


def test_infinite_plane_is_a_thin_slab_with_its_top_at_the_plane():
    m = shapes_model()
    slab, pose = geom_shape(m, geom_id(m, "floor"))
    assert np.allclose(slab.lengths, [2 * INFINITE_PLANE_HALF_SIZE_M] * 2 + [PLANE_THICKNESS_M])
    assert pose[2, 3] + PLANE_THICKNESS_M / 2 == pytest.approx(0.0)


def test_invisible_and_collision_only_geoms_are_not_drawn():
    m = shapes_model()
    drawn = drawn_geoms(m)
    assert geom_id(m, "hidden") not in drawn and geom_id(m, "collision") not in drawn
    assert geom_id(m, "box") in drawn and geom_id(m, "floor") in drawn


# --- colours, motion, poses --------------------------------------------------------------------------------------

def test_colours_per_team_ball_turf_and_model_rgba(match_model):
    palette = GeomPalette(team_colour_map(HOME, AWAY))
    owner = [mujoco.mj_id2name(match_model, mujoco.mjtObj.mjOBJ_BODY, b) for b in match_model.geom_bodyid]
    for g in drawn_geoms(match_model):
        colour, _ = palette.colour(match_model, g)
        if owner[g].startswith(tuple(HOME)):
            assert colour == HOME_BLUE
        elif owner[g].startswith(tuple(AWAY)):
            assert colour == AWAY_RED
        elif owner[g].startswith("ball"):
            assert colour == BALL_ORANGE
        else:
            assert colour == FIELD_GREEN  # the floor plane, left at MuJoCo's grey
    m = shapes_model()
    assert palette.colour(m, geom_id(m, "line")) == (0xFFFFFF, 1.0)


def test_hex_colour_accepts_ints_and_unit_rgb():
    assert hex_colour(0x123456) == 0x123456
    assert hex_colour((1.0, 0.5, 0.0)) == 0xFF8000
    with pytest.raises(ValueError):
        hex_colour(0x1000000)


def test_only_jointed_bodies_are_animated_and_only_free_ones_move(match_model):
    m = shapes_model()
    assert [body_motion(m, b) for b in range(m.nbody)] == ["static", "rotating", "static"]
    scene = MatchScene(match_model)
    assert len(scene.animated) == match_model.nbody - 1  # every NAO link has a hinge
    assert len(scene.free) == N_ROBOTS + 1  # torsos and the ball


def test_poses_in_parent_frames_compose_back_to_world_poses(match_model):
    scene = MatchScene(match_model)
    _, data, _ = next(synthetic_match(match_model, 1.0, seed=3))
    world = {0: np.eye(4)}
    for b, rel in zip(scene.animated, scene.body_matrices(data), strict=True):
        world[b] = world[match_model.body_parentid[b]] @ rel
    for b in scene.animated:
        assert np.allclose(world[b][:3, 3], data.xpos[b], atol=1e-5)
        assert np.allclose(world[b][:3, :3], data.xmat[b].reshape(3, 3), atol=1e-5)


# --- frames, captions, animation ---------------------------------------------------------------------------------

def test_frame_clock_takes_fps_frames_per_second_from_100_hz_calls():
    clock = FrameClock(FPS)
    taken = [k for k in range(100) if clock.due(k / 100) is not None]
    assert taken == list(range(0, 100, 4))
    with pytest.raises(ValueError):
        FrameClock(0.0)


def test_recorder_keeps_frames_and_caption_changes(match_model):
    rec = recorded(match_model, 2.0)
    assert rec.n_frames == 2 * FPS and rec.duration_s == pytest.approx(2.0 - 1 / FPS)
    assert [c for _, c in rec.captions] == ["home 0 - 0 away   00:00", "home 0 - 0 away   00:01"]
    assert rec.captions[1][0] == pytest.approx(1.0)
    clip = rec.animation().lower()
    assert len(clip) == len(rec.scene.animated)
    tracks = {t["name"] for c in clip for t in c["clip"]["tracks"]}
    assert tracks == {".quaternion", ".position"}


def test_still_runs_keep_only_their_ends():
    values = np.array([[0.0], [1.0], [1.0], [1.0], [1.0], [2.0], [3.0]])
    assert moving_keys(values, 1e-9).tolist() == [True, True, False, False, True, True, True]


def test_a_still_scene_records_two_keys_per_track(match_model):
    rec = MatchRecorder(match_model, fps=FPS)
    data = mujoco.MjData(match_model)
    mujoco.mj_kinematics(match_model, data)
    for k in range(100):
        rec.add_frame(data, k / FPS)
    for clip in rec.animation().lower():
        for track in clip["clip"]["tracks"]:
            assert len(track["times"].data) == 2 * 2  # first and last frame, uint16


def test_recording_without_frames_says_so(match_model):
    with pytest.raises(ValueError, match="no frames"):
        MatchRecorder(match_model).html()


# --- the page ----------------------------------------------------------------------------------------------------

def test_page_is_self_contained(match_model):
    page = recorded(match_model, 1.0).html()
    assert "MeshCat.Viewer" in page and len(page) > 500_000  # the viewer bundle is inlined
    assert not re.search(r"<(script|img|link|iframe)[^>]*\b(src|href)\s*=", page, re.I)
    fetched = re.findall(r"fetch\(\s*[\"']([a-z]+):", page)
    assert fetched and set(fetched) == {"data"}
    assert "viewer.connect" not in page  # no websocket to a server
    assert "home 0 - 0 away" in page


def test_caption_cannot_close_the_script():
    overlay = caption_overlay([(0.0, "</script><b>")])
    assert "</script><b>" not in overlay and overlay.count("</script>") == 1


def test_offline_window_keeps_the_scene_tree_as_meshcats_server():
    import meshcat

    window = OfflineWindow()
    vis = meshcat.Visualizer(window=window)
    vis["a/b"].set_property("visible", False)
    vis["a/b"].set_object(mg.Box([1, 1, 1]))  # replaces the object and drops its properties, as the server does
    vis["a/b/c"].set_transform(np.eye(4))
    assert window.nodes["/meshcat/a/b"]["properties"] == []
    vis["a"].delete()
    assert window.nodes == {}


def test_file_grows_by_the_expected_bytes_per_frame(match_model, tmp_path):
    sizes = {s: recorded(match_model, s).save_html(tmp_path / f"{s}.html").stat().st_size for s in (2.0, 6.0)}
    scene = MatchScene(match_model)
    floats = 4 * len(scene.animated) + 3 * len(scene.free)
    tracks = len(scene.animated) + len(scene.free)
    per_frame = (4 * floats + 2 * tracks) * 4 / 3  # float32 values, uint16 times, base64
    measured = (sizes[6.0] - sizes[2.0]) / (4.0 * FPS)
    assert measured == pytest.approx(per_frame, rel=0.03)


# --- cameras -----------------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def pitch_model() -> mujoco.MjModel:
    return pitch_scene(N_ROBOTS // 2).compile()


def standing_height_m(model: mujoco.MjModel, prefix: str) -> float:
    """Soles to head of one robot, from its geoms' boxes in the initial pose [m]."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    z = []
    for g in drawn_geoms(model):
        if mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g]).startswith(prefix):
            rot = data.geom_xmat[g].reshape(3, 3)
            centre, half = data.geom_xpos[g] + rot @ model.geom_aabb[g][:3], np.abs(rot) @ model.geom_aabb[g][3:]
            z += [centre[2] - half[2], centre[2] + half[2]]
    return max(z) - min(z)


def test_broadcast_view_keeps_the_pitch_in_frame_and_fills_its_width(pitch_model):
    scene = MatchScene(pitch_model)
    half = framed_half_extent_m(pitch_model, scene.geoms)
    field = field_for_team_size(N_ROBOTS // 2)
    assert half[0] >= field.half_length_m + field.goal_depth_m and half[1] >= field.half_width_m  # goals, lines
    assert half[2] >= standing_height_m(pitch_model, HOME[0])
    ndc = project_ndc(scene.broadcast, box_corners(half))
    assert np.all(ndc[:, 2] > 0) and np.all(np.abs(ndc[:, :2]) <= 1.0)
    assert np.abs(ndc[:, 0]).max() >= 1.0 - FRAME_MARGIN - 0.01  # no wider frame than the pitch needs
    x, y, z = scene.broadcast.position_m
    assert y < -half[1] and z > 0  # from behind the near touch line, looking down


def test_broadcast_view_shows_a_nao_on_the_far_touch_line_50_px_tall_at_720p(pitch_model):
    height_m = standing_height_m(pitch_model, HOME[0])
    far_line_y_m = field_for_team_size(N_ROBOTS // 2).half_width_m
    ndc = project_ndc(MatchScene(pitch_model).broadcast, [[0.0, far_line_y_m, 0.0], [0.0, far_line_y_m, height_m]])
    assert (ndc[1, 1] - ndc[0, 1]) / 2 * 720 >= 50  # the old view (5.5 m back, 4.5 m up, 75 deg) drew it 28 px


def test_projection_puts_the_target_in_the_middle_and_the_right_on_the_right():
    view = broadcast_view((3.0, 2.0, 0.5))
    ndc = project_ndc(view, [view.target_m, [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    assert np.allclose(ndc[0, :2], 0.0, atol=1e-9)
    assert ndc[1, 0] > 0 and ndc[2, 1] > 0 and ndc[2, 0] == pytest.approx(0.0, abs=1e-9)


def test_the_ball_camera_follows_the_ball_when_there_is_one(match_model):
    assert MatchScene(match_model).ball_path.endswith("/ball0")
    assert MatchScene(shapes_model()).ball_path is None
    page = recorded(match_model, 0.2).html()
    assert f'id="{CAMERA_BAR_ID}"' in page and '"ball_path": ["meshcat", "match", "ball0"]' in page


# --- bad paths ---------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("where", ["missing/folder/match.html", ".", "/proc/match.html"])
def test_unwritable_path_fails_before_anything_is_recorded(match_model, tmp_path, where):
    path = tmp_path / where if not where.startswith("/") else Path(where)
    with pytest.raises(UnwritablePathError, match="cannot write the recording"):
        MatchRecorder(match_model, html_path=path)


def test_checking_a_path_leaves_it_as_it_was(tmp_path):
    new, old = tmp_path / "new.html", tmp_path / "old.html"
    old.write_text("keep me")
    assert check_writable(new) == new and not new.exists()
    check_writable(old)
    assert old.read_text() == "keep me"


def test_save_html_writes_to_the_checked_path(match_model, tmp_path):
    rec = recorded(match_model, 0.2, html_path=tmp_path / "m.html")
    assert rec.save_html() == tmp_path / "m.html" and (tmp_path / "m.html").stat().st_size > 0


# --- live --------------------------------------------------------------------------------------------------------

def test_live_viewer_sends_frames_at_its_rate(match_model):
    from envs.viewer import LiveViewer

    viewer = LiveViewer(match_model, team_colour_map(HOME, AWAY), fps=10.0)
    try:
        assert viewer.url.startswith("http://127.0.0.1:")
        sent = [viewer.update(d, t, caption=c) for t, d, c in synthetic_match(match_model, 0.3)]
        assert sum(sent) == 3
    finally:
        viewer.close()


# --- browser ---------------------------------------------------------------------------------------------------

REPO = Path(__file__).resolve().parent.parent
EXAMPLE_MATCH = ["--home", "chaser", "--away", "formation", "--minutes", "0.2"]  # 12 s, as a user runs it
CAPTION_RE = r"chaser \(blue\) \d+ - \d+ formation \(red\) +00:\d\d"
LOAD_WAIT_S = 60.0  # how long to wait for the page to start playing before calling it broken (CPU-only WebGL)


@pytest.fixture(scope="module")
def example_recording(tmp_path_factory) -> Path:
    """The page examples/match.py writes for a 12 s match."""
    why = missing_browser()
    if why:
        pytest.skip(why)
    page = tmp_path_factory.mktemp("example") / "match.html"
    subprocess.run([sys.executable, str(REPO / "examples" / "match.py"), *EXAMPLE_MATCH, "--html", str(page)],
                   cwd=REPO, check=True, capture_output=True, timeout=600)
    return page


@pytest.fixture
def chromium(example_recording, tmp_path):
    driver = headless_chromium(tmp_path / "profile")
    try:
        driver.get(example_recording.as_uri())
        _wait_for(driver, "return !!(window.viewer && window.match_cameras && viewer.animator.actions.length > 0 "
                          "&& viewer.animator.time > 0)")
        yield driver
    finally:
        driver.quit()


def _wait_for(driver, script: str, *args) -> None:
    deadline = time.monotonic() + LOAD_WAIT_S
    while not driver.execute_script(script, *args):
        assert time.monotonic() < deadline, f"the page never got to: {script}"
        time.sleep(0.1)


REPLAY_SPEED = 0.25  # the 12 s match replayed at a quarter speed: CPU WebGL leaves a script 1-2 s per call here
REPLAY_JS = "viewer.animator.mixer.timeScale = arguments[0]; viewer.animator.reset(); viewer.animator.play();"

SCENE_COLOURS_JS = """
const seen = {};
viewer.scene.traverse(o => { if (o.isMesh && o.visible && o.material && o.material.color) {
  const c = o.material.color.getHex(); seen[c] = (seen[c] || 0) + 1; } });
return seen;"""

WORLD_POSITIONS_JS = """
return [viewer.animator.time, arguments[0].map(path => {
  const p = new MeshCat.THREE.Vector3(); viewer.scene_tree.find(path).object.getWorldPosition(p); return p.toArray();
})];"""

CAMERA_JS = """
const THREE = MeshCat.THREE, cam = viewer.camera, target = viewer.controls.target;
const ball = new THREE.Vector3(); viewer.scene_tree.find(arguments[0]).object.getWorldPosition(ball);
const ndc = arguments[1].map(p => new THREE.Vector3(p[0], p[2], -p[1]).project(cam).toArray());  // z-up to y-up
return {view: match_cameras.view(), position: cam.position.toArray(), target: target.toArray(),
        ball: ball.toArray(), ndc: ndc, aspect: cam.aspect};"""


def _pixel_colours(png_b64: str) -> np.ndarray:
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(base64.b64decode(png_b64))).convert("RGB")).astype(int)


def _has_hue(pixels: np.ndarray, colour: int, tol: int = 70, min_pixels: int = 30) -> bool:
    rgb = np.array([(colour >> 16) & 255, (colour >> 8) & 255, colour & 255])
    unit = rgb / np.linalg.norm(rgb)
    norms = np.linalg.norm(pixels, axis=-1, keepdims=True) + 1e-9
    close = np.linalg.norm(pixels / norms - unit, axis=-1) < tol / 255
    return int(close.sum()) >= min_pixels


def _split(path: str) -> list[str]:
    return [p for p in path.split("/") if p]


@pytest.mark.browser
def test_the_examples_recording_plays_in_headless_chromium(chromium, pitch_model):
    scene = MatchScene(pitch_model)
    counts = {int(k): v for k, v in chromium.execute_script(SCENE_COLOURS_JS).items()}
    owner = [mujoco.mj_id2name(pitch_model, mujoco.mjtObj.mjOBJ_BODY, b) for b in pitch_model.geom_bodyid]
    per_robot = sum(1 for g in scene.geoms if owner[g].startswith(HOME[0]))
    assert counts.get(HOME_BLUE, 0) == counts.get(AWAY_RED, 0) == N_ROBOTS // 2 * per_robot  # both whole teams
    assert counts.get(BALL_ORANGE) == 1
    assert re.fullmatch(CAPTION_RE, chromium.find_element("id", "match-caption").text)
    movers = [_split(scene.paths[b]) for b in scene.free]  # the torsos and the ball
    chromium.execute_script(REPLAY_JS, REPLAY_SPEED)
    t1, at1 = chromium.execute_script(WORLD_POSITIONS_JS, movers)
    shot1 = _pixel_colours(chromium.get_screenshot_as_base64())
    time.sleep(1.5)
    t2, at2 = chromium.execute_script(WORLD_POSITIONS_JS, movers)
    shot2 = _pixel_colours(chromium.get_screenshot_as_base64())
    assert t2 > t1 and np.abs(np.subtract(at2, at1)).max() > 0.05  # the animation advances
    assert np.mean(np.any(shot1 != shot2, axis=-1)) > 1e-4  # and the picture with it
    for colour in (HOME_BLUE, AWAY_RED, FIELD_GREEN):
        assert _has_hue(shot2, colour), f"no {colour:#08x} pixels on screen"
    assert not _has_hue(shot2, 0xFF00FF)  # the detector itself: nothing magenta is drawn
    resources = chromium.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    assert all(r.startswith(("data:", "blob:", "file:")) for r in resources)


@pytest.mark.browser
def test_the_viewers_cameras_frame_the_pitch_follow_the_ball_and_orbit(chromium, pitch_model):
    from selenium.webdriver.common.action_chains import ActionChains

    scene = MatchScene(pitch_model)
    ball, corners = _split(scene.ball_path), box_corners(framed_half_extent_m(pitch_model, scene.geoms)).tolist()
    cam = chromium.execute_script(CAMERA_JS, ball, corners)
    ndc = np.array(cam["ndc"])
    assert cam["view"] == "broadcast" and cam["aspect"] == pytest.approx(VIEWPORT_PX[0] / VIEWPORT_PX[1])
    assert np.all(np.abs(ndc[:, :2]) <= 1.0) and np.abs(ndc[:, 0]).max() > 0.9  # the pitch fills the frame's width

    chromium.execute_script(REPLAY_JS, REPLAY_SPEED)  # the ball moving while the camera follows it
    chromium.find_element("tag name", "body").send_keys("2")
    time.sleep(1.0)
    cam = chromium.execute_script(CAMERA_JS, ball, corners)
    offset = np.subtract(cam["position"], cam["target"])
    assert cam["view"] == "ball" and np.linalg.norm(np.subtract(cam["target"], cam["ball"])) < 0.5
    assert np.linalg.norm(offset) == pytest.approx(FOLLOW_DISTANCE_M, rel=0.05)

    canvas = chromium.find_element("css selector", "#meshcat-pane canvas")
    ActionChains(chromium).move_to_element(canvas).click_and_hold().move_by_offset(200, 0).release().perform()
    dragged = chromium.execute_script(CAMERA_JS, ball, corners)
    orbited = np.subtract(dragged["position"], dragged["target"])
    turn_rad = np.arccos(np.dot(orbited, offset) / np.linalg.norm(orbited) / np.linalg.norm(offset))
    assert turn_rad > 0.2 and np.linalg.norm(orbited) == pytest.approx(np.linalg.norm(offset), rel=0.01)  # orbited
    time.sleep(1.0)
    later = chromium.execute_script(CAMERA_JS, ball, corners)
    assert np.allclose(np.subtract(later["position"], later["target"]), orbited, atol=1e-3)  # the orbit is kept

    chromium.find_element("css selector", '#match-cameras button[data-view="broadcast"]').click()
    cam = chromium.execute_script(CAMERA_JS, ball, corners)
    x, y, z = scene.broadcast.position_m
    assert cam["view"] == "broadcast" and np.allclose(cam["position"], [x, z, -y], atol=1e-6)  # three.js is y-up
