"""Benchmark the match recording: HTML size of a match, the time to record and write it, and (--browser) to open it.

    python bench/recording_size.py [--minutes 2] [--fps 25] [--robots 8] [--out match.html] [--browser] [--json]

8 NAOs and a ball on a floor, every joint and every body moving in every frame (envs.viewer.synthetic: the
worst case for size; a real match, with robots standing still at times, records smaller). add_frame is called
at the 100 Hz control rate, as in a match. Goal (issue 5): a 2-minute match in at most 25 MB, opening in a browser
within 10 s. --browser opens the page in Debian's headless chromium (envs.viewer.browser, WebGL on the CPU) and
times it from the request to the animation playing. With --json one JSON object on the last line.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from envs.viewer import MatchRecorder, team_colour_map
from envs.viewer.browser import headless_chromium, missing_browser
from envs.viewer.synthetic import synthetic_match
from nao_wbc.mujoco_model import floor_scene, robot_prefix

CONTROL_RATE_HZ = 100.0
SIZE_GOAL_MB = 25.0
OPEN_GOAL_S = 10.0
OPEN_WAIT_S = 120.0  # give up on the page after this long [s]


def bench(minutes: float, fps: float, robots: int, out: Path) -> dict:
    model = floor_scene(robots, balls=1).compile()
    half = robots // 2
    colours = team_colour_map([robot_prefix(i) for i in range(half)], [robot_prefix(i) for i in range(half, robots)])
    rec = MatchRecorder(model, colours, fps=fps, html_path=out)
    record_s = 0.0
    for t, data, caption in synthetic_match(model, 60.0 * minutes, CONTROL_RATE_HZ):
        t0 = time.perf_counter()
        rec.add_frame(data, t, caption=caption)
        record_s += time.perf_counter() - t0
    t0 = time.perf_counter()
    path = rec.save_html()
    write_s = time.perf_counter() - t0
    size_mb = path.stat().st_size / 1e6
    return {
        "minutes": minutes,
        "fps": fps,
        "robots": robots,
        "animated_bodies": len(rec.scene.animated),
        "frames": rec.n_frames,
        "size_mb": size_mb,
        "size_goal_mb": SIZE_GOAL_MB * minutes / 2.0,
        "record_ms_per_control_tick": 1e3 * record_s / round(60.0 * minutes * CONTROL_RATE_HZ),
        "write_s": write_s,
        "path": str(path),
    }


def open_seconds(page: Path, profile_dir: Path) -> float:
    """Wall seconds from asking headless chromium for the page to its animation playing."""
    driver = headless_chromium(profile_dir)
    try:
        start = time.perf_counter()
        driver.get(page.as_uri())
        while time.perf_counter() - start < OPEN_WAIT_S:
            if driver.execute_script("return !!(window.viewer && viewer.animator.actions.length > 0 "
                                     "&& viewer.animator.time > 0)"):
                return time.perf_counter() - start
            time.sleep(0.05)
        raise RuntimeError(f"{page} was not playing after {OPEN_WAIT_S:g} s")
    finally:
        driver.quit()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=2.0, help="simulated match length [min]")
    parser.add_argument("--fps", type=float, default=25.0, help="recorded frames per simulated second")
    parser.add_argument("--robots", type=int, default=8, help="NAOs on the floor (half blue, half red)")
    parser.add_argument("--out", type=Path, default=None, help="where to write the page (default: a temp folder)")
    parser.add_argument("--browser", action="store_true", help="also time opening it in headless chromium")
    parser.add_argument("--json", action="store_true", help="print one JSON object on the last line")
    args = parser.parse_args()
    if args.browser and missing_browser():
        parser.error(f"--browser {missing_browser()}")
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp) / "match.html"
        r = bench(args.minutes, args.fps, args.robots, out)
        if args.browser:
            r["open_s"] = open_seconds(out, Path(tmp) / "profile")
        r["path"] = str(args.out) if args.out else None  # the temp folder is gone
    print(f"{r['minutes']:g} min, {r['robots']} NAOs + ball, {r['fps']:g} fps: {r['frames']} frames of "
          f"{r['animated_bodies']} bodies -> {r['size_mb']:.1f} MB (goal <= {r['size_goal_mb']:.0f} MB)")
    print(f"recording {r['record_ms_per_control_tick']:.3f} ms per 10 ms control tick; writing {r['write_s']:.2f} s")
    if "open_s" in r:
        print(f"headless chromium (CPU WebGL) plays it {r['open_s']:.1f} s after asking (goal <= {OPEN_GOAL_S:g} s)")
    if args.json:
        print(json.dumps(r))


if __name__ == "__main__":
    main()
