"""Grasp policies: observation (and, for the oracle, ground truth) -> world grasps."""
