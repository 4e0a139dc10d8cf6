"""Object-closeness sources F_O: the current view -> max(1 - d / 5, 0) per object (K targets, container, goal).

``ColourCloseness`` is the non-learned predictor: d is the distance the colour segment and depth give
(`policies.htp.perception`), 0 where the object is not in view. ``CNNCloseness`` is the paper's learned F_O
(`policies.learned`, shipped checkpoint ``closeness``, card docs/models/closeness.md), its raw scores mapped
onto HTP's thresholds by the calibration its card holds (`calibrate`; fitted on val by `mjhot train closeness`,
`policies.learned.training.calibration`). ``RandomCloseness`` is the ablation of the paper's appendix A.1
(random closeness scores).
"""

from __future__ import annotations

import numpy as np

from policies.htp.modules import Module, StepContext
from policies.htp.perception import CLOSENESS_RANGE_M, closeness_of
from policies.learned.infer import FrameModel


class ColourCloseness(Module):
    name = "colour"

    def __init__(self, scale: float = CLOSENESS_RANGE_M, seed: int = 0) -> None:
        super().__init__(seed)
        self.scale = float(scale)

    def closeness(self, ctx: StepContext) -> np.ndarray:
        out = np.zeros(ctx.k + 2, dtype=np.float32)
        for obj, det in ctx.detections.items():
            out[obj] = closeness_of(det.distance, self.scale)
        return out

    def positions(self, ctx: StepContext) -> np.ndarray:
        out = np.full((ctx.k + 2, 2), np.nan)
        for obj, det in ctx.detections.items():
            if closeness_of(det.distance, self.scale) > 0:
                out[obj] = det.xy
        return out


def calibrate(pred: np.ndarray, calibration: dict | None) -> np.ndarray:
    """Raw closeness scores -> calibrated ones: the raw-score ``thresholds`` of a card's calibration
    (`policies.learned.training.calibration.fit_calibration`) mapped onto its ``targets`` (HTP's thresholds),
    linearly in between; None: unchanged."""
    if not calibration:
        return pred
    xs = [0.0, *calibration["thresholds"], 1.0]
    ys = [0.0, *calibration["targets"], 1.0]
    return np.interp(pred, xs, ys).astype(np.float32)


SIGHTING_MIN = 0.05  # a CNN score above this (d < 4.75 m) lends the object the colour segment's position


class CNNCloseness(Module):
    """The closeness CNN on the current RGB-D frame. It says how close each object is, not where: the
    position of an object it scores above 0 comes from the colour segment where the segmenter has one
    (pick-drop drives to such sightings), else it is unknown (pick-drop drives to the node)."""

    name = "cnn"

    def __init__(self, checkpoint: str | None = None, seed: int = 0) -> None:
        super().__init__(seed)
        self.net = FrameModel("closeness", checkpoint)
        self.k = int(self.net.model.k)
        # Fitted on val by `mjhot train closeness` (policies.learned.training.calibration): raw score
        # thresholds that map onto HTP's discover threshold and F_O^th.
        self.calibration = self.net.card.get("calibration")

    def closeness(self, ctx: StepContext) -> np.ndarray:
        if ctx.k != self.k:
            raise ValueError(
                f"the closeness CNN was trained for K = {self.k} targets, this episode has K = {ctx.k}: train one on "
                f"frames of K = {ctx.k} episodes (mjhot collect, mjhot train closeness) or use closeness='colour'"
            )
        return calibrate(np.asarray(self.net(ctx.rgb, ctx.depth), dtype=np.float32), self.calibration)

    def positions(self, ctx: StepContext) -> np.ndarray:
        out = np.full((ctx.k + 2, 2), np.nan)
        for obj, det in ctx.detections.items():
            if ctx.closeness.size and ctx.closeness[obj] > SIGHTING_MIN:
                out[obj] = det.xy
        return out


class RandomCloseness(Module):
    """Uniform random scores in [0, 1) for every object, every step."""

    name = "random"

    def closeness(self, ctx: StepContext) -> np.ndarray:
        return self.rng.random(ctx.k + 2).astype(np.float32)

    def positions(self, ctx: StepContext) -> None:
        return None
