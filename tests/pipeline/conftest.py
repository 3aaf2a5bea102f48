"""Demonstrations along a known path: piecewise-constant velocity and force."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pytest

from cprim.schemas import Demonstration

#: One piece of a path: (duration_s, velocity_m_s (3,), force_n (3,)).
Piece = tuple[float, Sequence[float], Sequence[float]]
PathDemo = Callable[..., Demonstration]


def path_demonstration(
    pieces: Sequence[Piece],
    *,
    rate_hz: float = 100.0,
    position_noise_m: float = 5e-5,
    force_noise_n: float = 0.1,
    seed: int = 0,
    source: str = "path",
) -> Demonstration:
    """Sampled at ``rate_hz`` on both streams, white noise on each axis (seeded)."""
    durations = np.array([p[0] for p in pieces])
    velocity = np.array([p[1] for p in pieces], dtype=float)
    force = np.array([p[2] for p in pieces], dtype=float)
    starts = np.concatenate([[0.0], np.cumsum(durations)])
    count = round(starts[-1] * rate_hz) + 1
    t_ns = np.round(np.arange(count) * 1e9 / rate_hz).astype(np.int64)
    t_s = t_ns * 1e-9
    elapsed = np.clip(t_s[:, None] - starts[None, :-1], 0.0, durations[None, :])
    position = elapsed @ velocity
    piece = np.clip(np.searchsorted(starts, t_s, side="right") - 1, 0, len(pieces) - 1)
    rng = np.random.default_rng(seed)
    return Demonstration(
        source=source,
        pose_t_ns=t_ns,
        position_m=position + rng.normal(0.0, position_noise_m, position.shape),
        wrench_t_ns=t_ns,
        force_n=force[piece] + rng.normal(0.0, force_noise_n, (count, 3)),
    )


@pytest.fixture
def path_demo() -> PathDemo:
    """:func:`path_demonstration`."""
    return path_demonstration
