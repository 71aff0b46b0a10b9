"""Get-ups from real falls: the push trial's falls, each saved as the robot lay, got up from again alone.

    python bench/getup_replay.py [--primitive walk] [--push-n 5] [--seconds 300] [--robots 4] [--seed K]
                                 [--save falls.npz] [--json]
    python bench/getup_replay.py --load falls.npz [--json]

The push trial (`python -m nao_wbc.trial --push-n N`) knocks robots over every few seconds, walking, turning or
standing, as a match does. Each fall is saved on the tick it is detected: the robot's state, its servo targets,
its motors' heat and the solver's warm start. Each is then replayed alone on a plain floor, with the get-up as it
is now, and counted by how the robot lay when its first try began: got up at the first try, within the referee's
tries, and the median time of a first try that stood. Save the falls with one version of `nao_wbc/getup.py` and
`--load` them with another to compare the two on the same falls; the live outcome of each fall is printed beside
the replay's (a replay of unchanged code agrees with it).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: the figure is the body's, not the thread pool's

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from collections import defaultdict  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from nao_wbc.squad import GETUP_TRIES, RobotRecord, Squad  # noqa: E402
from nao_wbc.trial import run_trial  # noqa: E402

REPLAY_LIMIT_S = 30.0  # a replay that neither stands nor is placed by then counts as not got up [s]


def _dofs(nao) -> np.ndarray:
    """The robot's velocity indices: its root's six, then its joints'."""
    return np.concatenate([np.arange(nao.root_dof.start, nao.root_dof.stop), nao.joint_dof])


@dataclass
class Falls:
    """Saved falls, one row each: the robot's qpos (root, joints) and qvel (root, joints), servo targets, motor
    heat (winding and body rise, in units of the rated rise), the solver's warm start for its dofs; and how the
    live get-up went (stood at the first try, its time [s], NaN if not)."""

    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    winding_rise: np.ndarray
    body_rise: np.ndarray
    warmstart: np.ndarray
    live_first_try: np.ndarray
    live_time_s: np.ndarray

    def __len__(self) -> int:
        return len(self.qpos)

    def save(self, path: Path) -> None:
        np.savez_compressed(path, **vars(self))

    @classmethod
    def load(cls, path: Path) -> Falls:
        if not path.is_file():
            raise FileNotFoundError(f"--load {path}: no such file (save falls with --save first)")
        try:
            f = np.load(path)
        except (OSError, ValueError) as e:
            raise ValueError(f"--load {path}: not a falls file saved with --save ({e})") from None
        with f:
            missing = [k for k in cls.__dataclass_fields__ if k not in f]
            if missing:
                raise ValueError(f"--load {path}: not a falls file, it lacks {', '.join(missing)}")
            return cls(**{k: f[k] for k in cls.__dataclass_fields__})


class FallRecorder:
    """Watches a squad after every tick (`run_trial(watch=...)`): saves each robot's state on the tick it falls,
    and how its get-up went once it stands again."""

    def __init__(self) -> None:
        self.rows: list[dict] = []
        self._open: dict[int, tuple[dict, int]] = {}  # robot down: (its row, its first-try get-ups before)

    def __call__(self, squad: Squad) -> None:
        for i, (nao, rec) in enumerate(zip(squad.robots, squad.records, strict=True)):
            if i in self._open and not rec.down:
                row, first_before = self._open.pop(i)
                row["live_first_try"] = rec.first_try_getups > first_before
                row["live_time_s"] = squad.getups[i].try_s if row["live_first_try"] else np.nan
            elif rec.down and i not in self._open:  # it fell on this tick: the get-up has just begun
                dofs = _dofs(nao)
                row = dict(qpos=np.concatenate([squad.data.qpos[nao.root_qpos], squad.data.qpos[nao.joint_qpos]]),
                           qvel=squad.data.qvel[dofs].copy(), ctrl=squad.data.ctrl[nao.actuators].copy(),
                           winding_rise=nao.motors.winding_rise.copy(), body_rise=nao.motors.body_rise.copy(),
                           warmstart=squad.data.qacc_warmstart[dofs].copy())
                self._open[i] = (row, rec.first_try_getups)
                self.rows.append(row)

    def falls(self) -> Falls:
        done = [r for r in self.rows if "live_first_try" in r]  # a fall still down at the end has no outcome
        columns = {k: np.array([r[k] for r in done]) for k in Falls.__dataclass_fields__}
        return Falls(**columns)


@dataclass
class Replay:
    lying: str  # how the robot lay when its first try began
    first_try: bool  # stood at the first try
    stood: bool  # stood within the referee's tries (else placed, or still down at REPLAY_LIMIT_S)
    time_s: float  # the first try's time if it stood [s], else NaN


def replay(squad: Squad, falls: Falls, k: int) -> Replay:
    """Fall k got up from alone in `squad` (one robot, a plain floor), where it lay but at the origin."""
    nao, getup, rec = squad.robots[0], squad.getups[0], squad.records[0]
    mujoco.mj_resetData(squad.model, squad.data)
    n_root = 7
    qpos = falls.qpos[k].copy()
    qpos[:2] = 0.0
    squad.data.qpos[nao.root_qpos], squad.data.qpos[nao.joint_qpos] = qpos[:n_root], qpos[n_root:]
    dofs = _dofs(nao)
    squad.data.qvel[dofs], squad.data.qacc_warmstart[dofs] = falls.qvel[k], falls.warmstart[k]
    squad.data.ctrl[nao.actuators] = falls.ctrl[k]
    nao.warm_motors(falls.winding_rise[k], falls.body_rise[k])
    mujoco.mj_forward(squad.model, squad.data)
    squad.records[0] = rec = RobotRecord(falls=1, down=True)
    getup.start(nao.joint_positions())
    lying = None
    end = squad.time_s + REPLAY_LIMIT_S
    while rec.down and squad.time_s < end:
        squad.tick()
        if lying is None and (getup.failed_tries or getup.standing):  # the first try is over
            lying = getup.lying.value
    first = rec.first_try_getups == 1
    return Replay(lying or getup.lying.value, first, rec.getups == 1, getup.try_s if first else float("nan"))


def summary(replays: list[Replay], falls: Falls) -> dict:
    """By how the robot lay: falls, got up at the first try (replayed and live), within the tries, median time."""
    groups = defaultdict(list)
    for k, r in enumerate(replays):
        groups[r.lying].append(k)
        groups["all"].append(k)
    out = {}
    for lying, ks in sorted(groups.items(), key=lambda kv: kv[0] == "all"):
        times = [replays[k].time_s for k in ks if replays[k].first_try]
        out[lying] = {"falls": len(ks), "first_try": sum(replays[k].first_try for k in ks),
                      "live_first_try": int(sum(bool(falls.live_first_try[k]) for k in ks)),
                      "stood": sum(replays[k].stood for k in ks),
                      "median_time_s": round(float(np.median(times)), 2) if times else None}
    out["all"]["agree_with_live"] = sum(bool(falls.live_first_try[k]) == r.first_try for k, r in enumerate(replays))
    return out


def _trial_falls(a: argparse.Namespace) -> Falls:
    recorder = FallRecorder()
    run_trial(a.primitive, a.seconds, a.robots, a.seed, progress=True, push_ns=a.push_n, watch=recorder)
    return recorder.falls()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--primitive", default="walk", help="what the pushed robots do (nao_wbc.trial's primitives)")
    p.add_argument("--push-n", type=float, default=5.0, help="push impulse [N s]")
    p.add_argument("--seconds", type=float, default=300.0, help="simulated trial length [s]")
    p.add_argument("--robots", type=int, default=4)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--save", type=Path, help="save the falls here (.npz) to replay them later")
    p.add_argument("--load", type=Path, help="replay these saved falls instead of running a trial")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on the last line")
    a = p.parse_args(argv)
    if a.save is not None and (a.save.suffix != ".npz" or not a.save.parent.is_dir()):
        p.error(f"--save {a.save}: give a .npz file in a folder that exists (checked before the trial runs)")
    try:
        falls = Falls.load(a.load) if a.load is not None else _trial_falls(a)
    except (OSError, ValueError) as e:  # a bad file or trial argument: say which, before any replay
        p.error(str(e))
    if a.save is not None and a.load is None:
        falls.save(a.save)
    if not len(falls):
        print("no falls to replay (a longer trial, or a harder push, knocks robots over)")
        return 0
    squad = Squad(1)
    replays = [replay(squad, falls, k) for k in tqdm(range(len(falls)), desc="replays", unit="fall",
                                                      file=sys.stderr, mininterval=1.0)]
    result = summary(replays, falls)
    print(f"{'lying':<8}{'falls':>7}{'first try':>11}{'(live)':>8}{f'within {GETUP_TRIES}':>10}{'median':>9}")
    for lying, r in result.items():
        t = "-" if r["median_time_s"] is None else f"{r['median_time_s']:.2f} s"
        print(f"{lying:<8}{r['falls']:>7}{r['first_try']:>11}{r['live_first_try']:>8}{r['stood']:>10}{t:>9}")
    print(f"the replay's first try agrees with the live one in {result['all']['agree_with_live']} of {len(falls)}")
    if a.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
