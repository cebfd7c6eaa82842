"""A RealSense-like depth error model for rendered depth images (the ``paper`` realism preset).

The renderer's z-buffer depth is exact. A stereo depth camera such as the paper's RealSense D455
is not: its error grows with the square of the distance (stereo disparity error, sigma = k z^2;
Intel gives an RMS error under 2 % at 4 m for the D455, i.e. k about 0.005 per metre), it has a
small systematic bias, and it returns no depth (0, the RealSense convention) in a band along
depth discontinuities, where one camera of the pair sees background the other cannot (edge holes),
plus a sprinkle of isolated invalid pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class DepthNoiseConfig:
    """Parameters of :func:`noisy_depth`.

    Attributes:
        sigma_k: standard deviation per squared metre: sigma(z) = sigma_k * z**2 (D455: about 0.005).
        bias: relative systematic error: depth is scaled by (1 + bias).
        edge_jump: relative depth step between neighbouring pixels that counts as a depth edge.
        edge_hole: probability that a pixel on a depth edge (either side) has no depth.
        hole_rate: probability of an isolated invalid pixel elsewhere.
        max_range: metres; depth beyond this is invalid (0), as the D455's usable range ends.
    """

    sigma_k: float = 0.005
    bias: float = 0.01
    edge_jump: float = 0.1
    edge_hole: float = 0.6
    hole_rate: float = 0.002
    max_range: float = 15.0

    def __post_init__(self) -> None:
        for name in ("edge_hole", "hole_rate"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"DepthNoiseConfig.{name} must be within [0, 1], got {v}")
        if self.sigma_k < 0 or self.edge_jump <= 0 or self.max_range <= 0:
            raise ValueError("DepthNoiseConfig needs sigma_k >= 0, edge_jump > 0 and max_range > 0")


def depth_edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """Pixels next to a relative depth step larger than ``jump`` (both sides of the step).

    Args:
        depth: HxW metres (inf where nothing was hit).
        jump: relative step, e.g. 0.1 for 10 %.

    Returns:
        HxW bool array.
    """
    d = np.where(np.isfinite(depth), depth, 1e3).astype(np.float32)
    edge = np.zeros(d.shape, dtype=bool)
    dx = np.abs(d[:, 1:] - d[:, :-1]) > jump * np.minimum(d[:, 1:], d[:, :-1])
    dy = np.abs(d[1:, :] - d[:-1, :]) > jump * np.minimum(d[1:, :], d[:-1, :])
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    edge[1:, :] |= dy
    edge[:-1, :] |= dy
    return edge


def noisy_depth(depth: np.ndarray, rng: np.random.Generator, config: DepthNoiseConfig | None = None) -> np.ndarray:
    """A new depth image with the RealSense-like error model applied (the input is not changed).

    Args:
        depth: HxW float metres, inf where nothing was hit.
        rng: the random generator (seeded by the caller: a re-used frame gets fresh noise).
        config: the error model; defaults when None.

    Returns:
        HxW float32 metres: noisy where valid, 0 in holes and beyond ``max_range``, inf stays inf.
    """
    cfg = config or DepthNoiseConfig()
    d = np.asarray(depth, dtype=np.float32)
    finite = np.isfinite(d)
    out = d * np.float32(1.0 + cfg.bias)
    if cfg.sigma_k > 0:
        dz = np.where(finite, d, np.float32(0.0))
        sigma = np.float32(cfg.sigma_k) * dz * dz
        noise = rng.standard_normal(d.shape, dtype=np.float32)
        out = np.where(finite, out + sigma * noise, out)
    holes = depth_edges(d, cfg.edge_jump) & (rng.random(d.shape, dtype=np.float32) < cfg.edge_hole)
    if cfg.hole_rate > 0:
        holes |= rng.random(d.shape, dtype=np.float32) < cfg.hole_rate
    holes |= finite & (d > cfg.max_range)
    out = np.where(holes, np.float32(0.0), out)
    out = np.where(finite, np.maximum(out, 0.0), out).astype(np.float32)
    out.flags.writeable = False
    return out
