"""Safe checkpoints: torch.save of plain state_dicts plus JSON metadata, read back with weights_only=True.

A checkpoint is one file holding {"format", "format_version", "algo", "metadata" (a JSON string),
"state" (name -> state_dict)}. Loading never unpickles arbitrary objects (torch.load(weights_only=True)
only rebuilds tensors and plain containers); SB3's own .zip save is never used for what ships, because
parts of it are pickled. Errors name the file and what was expected: a checkpoint of another method lists
the methods, a truncated or corrupted file says so.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import torch as th

from envs.actions import ACTION_NAMES
from tactics.features import FEATURE_SIZE

FORMAT = "nao-soccer-tactics"
FORMAT_VERSION = 1
ALGOS = ("dqn", "ppo", "hrl", "ac", "mfac")


# What a checkpoint without an "actions" entry was trained on: the paper's five primitives, before PASS.
PAPER_ACTIONS = ("walk", "turn_left", "turn_right", "kick", "stay")
# ... and one without a "features" entry saw: the features before the odometry (2026-12-24)
FEATURES_BEFORE_ODOMETRY = 40


class CheckpointError(ValueError):
    """A file that is not a usable checkpoint for what was asked."""


def check_action_space(metadata: dict, path: str | Path = "the checkpoint") -> None:
    """A CheckpointError naming both when a checkpoint's action space (`envs.actions`) or the size of the features
    it reads (`tactics.features`) is not this code's."""
    actions = tuple(metadata.get("actions", PAPER_ACTIONS))
    if actions != ACTION_NAMES:
        raise CheckpointError(
            f"{path} was trained on the action space {list(actions)} ({len(actions)} actions); this code's is "
            f"{list(ACTION_NAMES)} ({len(ACTION_NAMES)}): retrain it with `python -m tactics.train` (the models "
            "shipped in models/ are on this code's)")
    features = int(metadata.get("features", FEATURES_BEFORE_ODOMETRY))
    if features != FEATURE_SIZE:
        raise CheckpointError(
            f"{path} was trained on {features} observation features; this code's policies read {FEATURE_SIZE} "
            "(since 2026-12-24 with the robot's odometry): retrain it with `python -m tactics.train` (the models "
            "shipped in models/ are on this code's)")


def check_algo(algo: str) -> str:
    """algo if it is a learned method, else a ValueError listing them."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {list(ALGOS)}")
    return algo


def save_checkpoint(path: str | Path, algo: str, state: dict[str, dict], metadata: dict) -> Path:
    """Write atomically (a temporary file renamed over path), so a kill mid-write leaves the old file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    blob = {"format": FORMAT, "format_version": FORMAT_VERSION, "algo": check_algo(algo),
            "metadata": json.dumps(metadata, sort_keys=True), "state": state}
    tmp = path.with_name(path.name + ".tmp")
    th.save(blob, tmp)
    os.replace(tmp, path)
    return path


def load_checkpoint(path: str | Path, algo: str | None = None) -> tuple[dict[str, dict], dict]:
    """(state, metadata) of a checkpoint, checked: the file exists, is complete, is ours, and is of algo."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint file at {path}")
    try:
        blob = th.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for truncated, corrupted or foreign files
        raise CheckpointError(f"{path} is not a readable checkpoint (truncated, corrupted, or not a "
                              f"{FORMAT} file; only weights_only loading is allowed): {err}") from err
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a {FORMAT} checkpoint")
    if blob.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(f"{path} has format version {blob.get('format_version')!r}; "
                              f"this code reads version {FORMAT_VERSION}")
    found = blob.get("algo")
    if algo is not None and found != algo:
        raise CheckpointError(f"{path} is a {found!r} checkpoint, not {algo!r}; its method must be one of "
                              f"{list(ALGOS)} and match the one asked for (--algo {found})")
    try:
        metadata = json.loads(blob["metadata"])
    except (KeyError, TypeError, json.JSONDecodeError) as err:
        raise CheckpointError(f"{path} has no readable metadata: {err}") from err
    return blob["state"], metadata
