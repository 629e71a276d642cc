"""Training loss: the smooth-L1 losses of the paper's eqs. 5-9 plus one on Q.

Eqs. 6-8 average smooth-L1 over all N pixels of the cos 2phi, sin 2phi and
width maps (the paper's leading minus sign is a typo: the loss is minimised);
eq. 9 sums them.  The paper lists no loss for the quality map, which the
network must also learn; as in GR-ConvNet the same smooth-L1 is used for it
(``q_loss="bce"`` switches Q to binary cross-entropy, for bounded heads).
"""
from __future__ import annotations

import torch
import torch.nn.functional as F

from simgrasp.nets.blocks import MAP_NAMES

Q_LOSSES = ("smooth_l1", "bce")


def grasp_loss(pred: dict[str, torch.Tensor], target: dict[str, torch.Tensor], q_loss: str = "smooth_l1"
               ) -> tuple[torch.Tensor, dict[str, float]]:
    """(total, per-map values) for predicted and target maps (B, 1, S, S) each."""
    parts = {}
    for k in MAP_NAMES:
        p, t = pred[k], target[k].to(pred[k].dtype)
        if k == "q" and q_loss == "bce":
            parts[k] = F.binary_cross_entropy(p.clamp(1e-6, 1 - 1e-6), t)
        else:
            parts[k] = F.smooth_l1_loss(p, t)
    total = sum(parts.values())
    return total, {k: float(v.detach()) for k, v in parts.items()}
