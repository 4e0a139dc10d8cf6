"""What one RGB-D frame says about the task's objects: colour segments of the targets, container and goal.

Every prop is painted one saturated colour (`mjhot.props`: targets from ``TARGET_PALETTE``, the yellow
container, the green goal). A pixel belongs to object ``c`` when its hue is within ``hue_tol`` of the
paint's, its saturation at least the paint's minus ``sat_tol``, and its value at least ``value_frac`` of the
paint's; a segment also needs ``min_pixels`` pixels and heights (from depth) inside the prop's height band.
Under flat visuals that is an exact detector (no furniture, wall or floor material comes near the paints'
saturation). Under the benchmark's realistic visuals it is not: each room's light tints the paint, and
the episodes' distractors are painted 20 degrees of hue from the targets, so the ranges trade misses
against false detections; mjhot calibrate fits them on train houses (HTPConfig's defaults).

From a segment and the depth image we estimate the object's centre on the floor (each pixel's floor point
pushed one prop radius further along its ray, median over the segment) and its 2D distance from the base
centre, the quantity the pick/drop rule uses. This is the agent's own perception: nothing here reads the
simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from mjhot.props import CONTAINER_RGB, CONTAINER_SHAPE, GOAL_RGB, GOAL_SHAPE, TARGET_PALETTE, TARGET_SHAPE
from mjhot.robot import CameraConfig
from mjhot.robot.body import CAMERA_FORWARD
from policies.learned.frames import CLOSENESS_RANGE_M


@dataclass(frozen=True)
class Detection:
    """One object's segment in the current frame."""

    pixels: int
    distance: float  # m, estimated 2D distance from the base centre to the object's centre
    xy: tuple[float, float]  # estimated world (odometry frame) position of the object's centre
    bearing: float  # rad, left positive, from the base heading to the segment's median column
    column: float  # median image column of the segment


@dataclass(frozen=True)
class ObjectClass:
    name: str
    rgb: tuple[float, float, float]
    radius: float
    height: float


def object_classes(k: int) -> tuple[ObjectClass, ...]:
    """The ``k`` targets, then the container, then the goal: the order of closeness vectors (K + 2)."""
    if not 1 <= k <= len(TARGET_PALETTE):
        raise ValueError(f"K must be 1..{len(TARGET_PALETTE)} (the palette's size), got {k}")
    targets = tuple(ObjectClass(name, rgb, *TARGET_SHAPE) for name, rgb in TARGET_PALETTE[:k])
    return (
        *targets,
        ObjectClass("container", CONTAINER_RGB, *CONTAINER_SHAPE),
        ObjectClass("goal", GOAL_RGB, *GOAL_SHAPE),
    )


class ColourSegmenter:
    """Per-pixel object labels by paint colour, and per-object detections with depth (module docstring)."""

    def __init__(
        self,
        k: int,
        camera: CameraConfig | None = None,
        hue_tol: int = 5,
        sat_tol: int = 25,
        value_frac: float = 0.62,
        min_pixels: int = 20,
        max_distance: float = 8.0,
    ) -> None:
        self.k = int(k)
        self.classes = object_classes(self.k)
        self.camera = camera or CameraConfig()
        self.min_pixels = int(min_pixels)
        self.max_distance = float(max_distance)
        paint = (np.array([c.rgb for c in self.classes]) * 255).round().astype(np.uint8)[None]
        hsv = cv2.cvtColor(paint, cv2.COLOR_RGB2HSV)[0].astype(np.int32)
        # One lookup per hue (OpenCV hue is 0..179): which class, and that class's saturation/value floors.
        self._hue_class = np.full(180, -1, dtype=np.int16)
        for c, (h, _, _) in enumerate(hsv):
            for dh in range(-hue_tol, hue_tol + 1):
                self._hue_class[(h + dh) % 180] = c
        self._sat_min = np.clip(hsv[:, 1] - sat_tol, 0, 255).astype(np.uint8)
        self._val_min = np.clip(np.round(hsv[:, 2] * value_frac), 0, 255).astype(np.uint8)
        self._cand_sat = int(self._sat_min.min())
        self._cand_val = int(self._val_min.min())
        f = self.camera.focal_px
        w, h = self.camera.width, self.camera.height
        self.ru = (np.arange(w) - (w - 1) / 2.0) / f  # right offset per unit depth, per column
        self.rv = ((h - 1) / 2.0 - np.arange(h)) / f  # up offset per unit depth, per row

    def labels(self, rgb: np.ndarray) -> np.ndarray:
        """``(H, W)`` int16: the object index of each pixel (order of `object_classes`), -1 for none."""
        hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)
        out = np.full(hsv.shape[:2], -1, dtype=np.int16)
        cand = (hsv[..., 1] >= self._cand_sat) & (hsv[..., 2] >= self._cand_val)
        if not cand.any():
            return out
        rr, cc = np.nonzero(cand)
        px = hsv[rr, cc]
        cls = self._hue_class[px[:, 0]]
        ok = cls >= 0
        safe = np.where(ok, cls, 0)
        ok &= (px[:, 1] >= self._sat_min[safe]) & (px[:, 2] >= self._val_min[safe])
        out[rr[ok], cc[ok]] = cls[ok]
        return out

    def detect(
        self, rgb: np.ndarray, depth: np.ndarray, pose: np.ndarray, labels: np.ndarray | None = None
    ) -> dict[int, Detection]:
        """Detections by object index for the objects with a valid segment in this frame."""
        labels = self.labels(rgb) if labels is None else labels
        present = np.flatnonzero(np.bincount(labels[labels >= 0].ravel(), minlength=len(self.classes)))
        out: dict[int, Detection] = {}
        if present.size == 0:
            return out
        x, y, yaw = (float(v) for v in pose[:3])
        cy, sy = math.cos(yaw), math.sin(yaw)
        mount = self.camera.mount_height
        for c in present:
            cls = self.classes[int(c)]
            rr, cc = np.nonzero(labels == c)
            d = depth[rr, cc].astype(np.float64)
            z = mount + self.rv[rr] * d
            ok = np.isfinite(d) & (d > 0.02) & (d < self.max_distance) & (z > -0.1) & (z < cls.height + 0.15)
            if int(ok.sum()) < self.min_pixels:
                continue
            d, ru = d[ok], self.ru[cc[ok]]
            ahead = d + CAMERA_FORWARD  # from the base centre
            left = -d * ru
            rng = np.hypot(ahead, left)
            # Push each surface point one radius further along its (horizontal) ray: the centre, for the
            # pixels facing the camera; the median keeps the silhouette's edges from biasing it.
            scale = (rng + cls.radius) / np.maximum(rng, 1e-6)
            a, lft = float(np.median(ahead * scale)), float(np.median(left * scale))
            col = float(np.median(cc[ok]))
            out[int(c)] = Detection(
                pixels=int(ok.sum()),
                distance=math.hypot(a, lft),
                xy=(x + a * cy - lft * sy, y + a * sy + lft * cy),
                bearing=math.atan2(lft, a),
                column=col,
            )
        return out


def closeness_of(distance: float, scale: float = CLOSENESS_RANGE_M) -> float:
    """The paper's closeness label max(1 - d / scale, 0), scale 5 m."""
    return max(1.0 - distance / scale, 0.0)


def distance_of(closeness: float | np.ndarray, scale: float = CLOSENESS_RANGE_M) -> float | np.ndarray:
    """The distance (m) a closeness score stands for: the inverse of `closeness_of` above 0."""
    return scale * (1.0 - closeness)
