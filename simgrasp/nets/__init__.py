"""Pixel-wise grasp networks: EDINet, GG-CNN, GR-ConvNet; training, evaluation, detection, latency.

Public API (import from the submodules; this package imports nothing heavy):

- :class:`simgrasp.nets.detector.Detector` -- ``Detector.from_checkpoint(path)``,
  then ``detector(rgb, depth, K=None, n=1) -> list[Grasp]`` in source-image
  pixels; :func:`simgrasp.nets.detector.load_detector` for a checkpoint path
  or a ``module:function`` of your own with that signature;
- :func:`simgrasp.nets.registry.build_model` / ``ModelConfig`` --
  ``edinet | ggcnn | grconvnet``, input ``rgb | d | rgbd``, EDINet ablation
  ``variant`` ``baseline | residual | inception | full``;
- :mod:`simgrasp.nets.checkpoint` -- ``save_checkpoint`` / ``load_checkpoint``
  (state_dict + configs + provenance, read with ``weights_only=True``);
- :func:`simgrasp.nets.train.train` (``simgrasp train``),
  :func:`simgrasp.nets.evaluate.evaluate_checkpoint` (``simgrasp eval``),
  :func:`simgrasp.nets.latency.run_latency` (``simgrasp latency``).
"""
