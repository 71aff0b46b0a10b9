"""Small torch MLPs for the high-level (option) actors and critics."""

from __future__ import annotations

import torch as th
from torch import nn


def mlp(in_size: int, out_size: int, hidden: int = 64, layers: int = 2, out_gain: float = 1.0) -> nn.Sequential:
    """in -> (Linear, Tanh) x layers -> Linear out, orthogonally initialised (output layer scaled by out_gain)."""
    blocks: list[nn.Module] = []
    size = in_size
    for _ in range(layers):
        linear = nn.Linear(size, hidden)
        nn.init.orthogonal_(linear.weight, gain=2**0.5)
        nn.init.zeros_(linear.bias)
        blocks += [linear, nn.Tanh()]
        size = hidden
    head = nn.Linear(size, out_size)
    nn.init.orthogonal_(head.weight, gain=out_gain)
    nn.init.zeros_(head.bias)
    return nn.Sequential(*blocks, head)


def parameter_count(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def as_tensor(x) -> th.Tensor:
    return th.as_tensor(x, dtype=th.float32)
