"""Grasp representation, rectangle metric, training targets and decoding (no simulator needed)."""
from simgrasp.grasp.grasp import Grasp, WorldGrasp

__all__ = ["Grasp", "WorldGrasp"]
