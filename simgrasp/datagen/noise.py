"""Depth-sensor noise for simulated training data.

MuJoCo renders perfect depth; a real RGB-D camera does not deliver it.  A
network trained on perfect depth learns cues (razor-sharp edges, flat table,
no holes) that a real sensor never shows, and the preprocessing's
invalid-depth handling (inpainting) is never exercised.  This module turns a
perfect depth image into a plausible "stereo" depth image, seeded, with the
model of Dex-Net 2.0 / VGN / GIGA plus the holes of active-stereo sensors:

1. **Multiplicative scale error**: the whole image is multiplied by one
   scalar ``s ~ Gamma(k, theta)`` (k = 1000, theta = 0.001: mean 1, std 3.2 %),
   the depth-scale miscalibration Dex-Net models.  One draw per image, as in
   Dex-Net and GIGA (``np.random.gamma(k, theta)`` is a scalar there too).
2. **Additive correlated Gaussian noise**: a grid of i.i.d. N(0, sigma^2)
   samples at 1/``corr_px`` of the image resolution, upsampled bicubically
   and rescaled to a per-pixel standard deviation of sigma = 5 mm, added to
   every valid pixel.  The upsampling makes the noise spatially correlated
   over about ``corr_px`` pixels, like a stereo matcher's smooth, wavy error (Dex-Net's Gaussian-process noise is
   approximated exactly this way, ``gp_rescale_factor`` = 4).
3. **Missing depth at depth edges**: stereo matching fails where the depth
   jumps (occlusion shadows, mixed pixels).  Pixels within ``edge_band_px`` of
   a jump larger than ``edge_jump`` metres are dropped with probability
   ``edge_drop_prob``; the band width varies along the edge because the drop
   decision is made on a low-resolution random field.
4. **Random dropouts**: blobs of missing depth (specular or dark patches) from
   a thresholded low-resolution random field covering about
   ``blob_fraction`` of the image, plus isolated pixels with probability
   ``pixel_drop_prob``.

Missing pixels are set to ``invalid_value`` (0, the RealSense/Kinect
convention; NaN is also accepted).  Everything is drawn from the
``numpy.random.Generator`` the caller passes, so a scene's noise depends only
on the scene's seed.  Statistics are checked in ``tests/test_datagen_noise.py``.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class DepthNoise:
    """Parameters of the depth-noise model (defaults: Dex-Net / VGN / GIGA values, see module doc)."""

    gamma_shape: float = 1000.0
    gamma_scale: float = 0.001
    sigma: float = 0.005
    corr_px: float = 4.0
    edge_jump: float = 0.01
    edge_band_px: int = 2
    edge_drop_prob: float = 0.5
    blob_fraction: float = 0.005
    blob_px: float = 12.0
    pixel_drop_prob: float = 0.002
    invalid_value: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "DepthNoise":
        return cls(**{k: v for k, v in d.items() if k in cls.__dataclass_fields__})


def _lowres_field(rng: np.random.Generator, shape: tuple[int, int], cell_px: float) -> np.ndarray:
    """Standard-normal noise on a grid of ``cell_px`` pixels, upsampled bicubically to ``shape``."""
    h, w = shape
    gh, gw = int(np.ceil(h / cell_px)) + 1, int(np.ceil(w / cell_px)) + 1
    grid = rng.standard_normal((gh, gw)).astype(np.float32)
    field = cv2.resize(grid, (w, h), interpolation=cv2.INTER_CUBIC).astype(np.float64)
    # Interpolation between grid points lowers the variance (to ~0.73); rescale
    # so that ``sigma`` is the per-pixel standard deviation it claims to be.
    return field / max(float(field.std()), 1e-12)


def depth_edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """Boolean mask of pixels next to a depth discontinuity larger than ``jump`` metres."""
    d = np.nan_to_num(np.asarray(depth, float), nan=0.0)
    edge = np.zeros(d.shape, bool)
    dx = np.abs(np.diff(d, axis=1)) > jump
    dy = np.abs(np.diff(d, axis=0)) > jump
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    edge[1:, :] |= dy
    edge[:-1, :] |= dy
    return edge


def apply_depth_noise(depth: np.ndarray, rng: np.random.Generator, model: DepthNoise | None = None) -> np.ndarray:
    """A noisy copy of ``depth`` (H, W metres, float); the input is not modified.

    Pixels already invalid in the input (0 or NaN) stay invalid.
    """
    m = model or DepthNoise()
    clean = np.asarray(depth, dtype=np.float64)
    if clean.ndim != 2:
        raise ValueError(f"depth must be a 2-D image, got shape {clean.shape}")
    valid = np.isfinite(clean) & (clean > 0)
    shape = clean.shape

    # Draw every random quantity unconditionally and in a fixed order, so that
    # switching one effect off (a zero parameter) does not shift the others.
    scale = rng.gamma(m.gamma_shape, m.gamma_scale)
    additive = _lowres_field(rng, shape, m.corr_px) * m.sigma
    edge_field = rng.random((int(np.ceil(shape[0] / 4)) + 1, int(np.ceil(shape[1] / 4)) + 1)).astype(np.float32)
    blob_field = _lowres_field(rng, shape, m.blob_px)
    pixel_u = rng.random(shape)

    noisy = np.where(valid, clean * scale + additive, 0.0)

    holes = np.zeros(shape, bool)
    if m.edge_drop_prob > 0 and m.edge_band_px > 0:
        edge = depth_edges(np.where(valid, clean, 0.0), m.edge_jump)
        k = 2 * int(m.edge_band_px) + 1
        band = cv2.dilate(edge.astype(np.uint8), np.ones((k, k), np.uint8)) > 0
        # Nearest-neighbour upsampling keeps the decision constant over 4 x 4
        # patches: holes come in chunks along the edge, not as salt.
        u = cv2.resize(edge_field, (shape[1], shape[0]), interpolation=cv2.INTER_NEAREST)
        holes |= band & (u < m.edge_drop_prob)
    if m.blob_fraction > 0:
        # Threshold of a unit-variance field: the covered fraction is the normal tail.
        from scipy.stats import norm

        holes |= blob_field > norm.isf(m.blob_fraction)
    if m.pixel_drop_prob > 0:
        holes |= pixel_u < m.pixel_drop_prob

    out = np.where(valid & ~holes, noisy, m.invalid_value)
    out[valid & ~holes & (out <= 0)] = m.invalid_value  # a negative depth is not a measurement
    return out.astype(np.float32)
