"""Match recording and viewing: geoms to meshcat shapes, team colours, body poses through the tree, frames and
captions, the HTML page offline and its size per frame, unwritable paths, live viewer; and, marked browser, the
page in headless Debian chromium (field, both teams, ball, the animation advancing, opened within 10 s)."""

from __future__ import annotations

import base64
import re
import time
from pathlib import Path

import meshcat.geometry as mg
import mujoco
import numpy as np
import pytest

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
from envs.viewer.page import OfflineWindow, caption_overlay
from envs.viewer.recorder import moving_keys
from envs.viewer.scene import FrameClock, GeomPalette, MatchScene, body_motion, drawn_geoms, hex_colour
from envs.viewer.shapes import INFINITE_PLANE_HALF_SIZE_M, PLANE_THICKNESS_M, geom_shape
from envs.viewer.synthetic import synthetic_match
from nao_wbc.mujoco_model import floor_scene, robot_prefix

N_ROBOTS = 8
HOME = [robot_prefix(i) for i in range(N_ROBOTS // 2)]
AWAY = [robot_prefix(i) for i in range(N_ROBOTS // 2, N_ROBOTS)]
FPS = 25.0
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
OPEN_LIMIT_S = 10.0  # the issue: a 2-minute match's recording opens in a browser within 10 s
MATCH_S = 120.0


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


# --- browser -----------------------------------------------------------------------------------------------------

def _chromium():
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
        pytest.skip("needs Debian's chromium and chromium-driver (apt-get install chromium chromium-driver)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1280,800",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader",  # WebGL on the CPU
                "--host-resolver-rules=MAP * ~NOTFOUND"):  # offline: no name resolves
        opts.add_argument(arg)
    return webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)


SCENE_COLOURS_JS = """
const seen = {};
viewer.scene.traverse(o => { if (o.isMesh && o.visible && o.material && o.material.color) {
  const c = o.material.color.getHex(); seen[c] = (seen[c] || 0) + 1; } });
return seen;"""

BALL_POSITION_JS = """
const node = viewer.scene_tree.find(["meshcat", "match", "ball0"]).object;
const p = new MeshCat.THREE.Vector3(); node.getWorldPosition(p); return [viewer.animator.time, p.x, p.y];"""


def _wait_until_playing(driver, n_clips: int) -> float:
    start = time.perf_counter()
    while time.perf_counter() - start < OPEN_LIMIT_S:
        if driver.execute_script("return !!(window.viewer && viewer.animator.actions.length === arguments[0] "
                                 "&& viewer.animator.time > 0)", n_clips):
            return time.perf_counter() - start
        time.sleep(0.1)
    return float("inf")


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


@pytest.mark.browser
def test_recorded_match_plays_in_headless_chromium(match_model, tmp_path):
    rec = recorded(match_model, MATCH_S, rate_hz=FPS)  # every body moving in every frame: the largest file
    page = rec.save_html(tmp_path / "match.html")
    driver = _chromium()
    try:
        start = time.perf_counter()
        driver.get(page.as_uri())
        opened_s = (time.perf_counter() - start) + _wait_until_playing(driver, len(rec.scene.animated))
        assert opened_s <= OPEN_LIMIT_S, f"took {opened_s:.1f} s to open and start playing"
        colours = driver.execute_script(SCENE_COLOURS_JS)
        counts = {int(k): v for k, v in colours.items()}
        owner = [mujoco.mj_id2name(match_model, mujoco.mjtObj.mjOBJ_BODY, b) for b in match_model.geom_bodyid]
        per_robot = sum(1 for g in drawn_geoms(match_model) if owner[g].startswith(HOME[0]))
        assert counts.get(HOME_BLUE, 0) == counts.get(AWAY_RED, 0) == N_ROBOTS // 2 * per_robot
        assert counts.get(BALL_ORANGE) == 1 and counts.get(FIELD_GREEN) == 1
        caption = driver.find_element("id", "match-caption").text
        assert re.fullmatch(r"home \d - 0 away +00:\d\d", caption)
        t1, *ball1 = driver.execute_script(BALL_POSITION_JS)
        shot1 = _pixel_colours(driver.get_screenshot_as_base64())
        time.sleep(1.5)
        t2, *ball2 = driver.execute_script(BALL_POSITION_JS)
        shot2 = _pixel_colours(driver.get_screenshot_as_base64())
        assert t2 > t1 and np.hypot(ball2[0] - ball1[0], ball2[1] - ball1[1]) > 0.05  # the animation advances
        assert np.mean(np.any(shot1 != shot2, axis=-1)) > 1e-4  # and the picture with it
        for colour in (HOME_BLUE, AWAY_RED, FIELD_GREEN):
            assert _has_hue(shot2, colour), f"no {colour:#08x} pixels on screen"
        assert not _has_hue(shot2, 0xFF00FF)  # the detector itself: nothing magenta is drawn
        resources = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
        assert all(r.startswith(("data:", "blob:", "file:")) for r in resources)
    finally:
        driver.quit()
