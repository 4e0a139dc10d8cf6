"""Episode videos: the camera's RGB and depth beside the top-down map, one frame per step, as MP4."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

DEPTH_RANGE_M = 8.0


def colourise_depth(depth: np.ndarray, max_m: float = DEPTH_RANGE_M) -> np.ndarray:
    """Depth in metres -> RGB (near bright, far dark; missing depth, 0 or NaN, black), for people to look at."""
    d = np.clip(np.nan_to_num(depth / max_m, nan=1.0), 0.0, 1.0)
    grey = (255 * (1.0 - d)).astype(np.uint8)
    rgb = cv2.cvtColor(cv2.applyColorMap(grey, cv2.COLORMAP_INFERNO), cv2.COLOR_BGR2RGB)
    missing = ~(np.asarray(depth) > 0)
    if missing.any():
        rgb[missing] = 0
    return rgb


def _fit_height(img: np.ndarray, height: int) -> np.ndarray:
    if img.shape[0] == height:
        return img
    width = max(1, int(round(img.shape[1] * height / img.shape[0])))
    interp = cv2.INTER_AREA if img.shape[0] > height else cv2.INTER_NEAREST
    return cv2.resize(img, (width, height), interpolation=interp)


def side_by_side(panels: list[np.ndarray], height: int | None = None, gap: int = 4) -> np.ndarray:
    """Panels scaled to one height and joined left to right; width and height rounded to even numbers."""
    height = height or max(p.shape[0] for p in panels)
    height += height % 2
    scaled = [_fit_height(p if p.ndim == 3 else np.repeat(p[..., None], 3, -1), height) for p in panels]
    sep = np.full((height, gap, 3), 255, dtype=np.uint8)
    parts: list[np.ndarray] = []
    for i, p in enumerate(scaled):
        if i:
            parts.append(sep)
        parts.append(p)
    frame = np.concatenate(parts, axis=1)
    if frame.shape[1] % 2:
        frame = np.concatenate([frame, np.full((height, 1, 3), 255, np.uint8)], axis=1)
    return frame


def outlined_text(
    img: np.ndarray,
    text: str,
    origin: tuple[int, int],
    scale: float = 0.45,
    colour: tuple[int, int, int] = (255, 255, 255),
    outline: tuple[int, int, int] = (0, 0, 0),
) -> None:
    """``text`` in ``colour`` with a one-pixel ``outline``, in place. The outline is the same thin glyphs drawn
    at the eight neighbouring offsets: a thicker stroke has wider glyph advances in OpenCV's Hershey fonts, so
    a thick outline under thin text drifts off it letter by letter."""
    x, y = origin
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            if dx or dy:
                cv2.putText(img, text, (x + dx, y + dy), cv2.FONT_HERSHEY_SIMPLEX, scale, outline, 1, cv2.LINE_AA)
    cv2.putText(img, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv2.LINE_AA)


def label(img: np.ndarray, text: str) -> np.ndarray:
    """A copy of ``img`` captioned with ``text`` at its top left."""
    out = img.copy()
    outlined_text(out, text, (6, 16))
    return out


class VideoWriter:
    """MP4 (H.264) through imageio-ffmpeg; frames go out as they come, so a crash keeps what was shown."""

    def __init__(self, path: str | Path, fps: float = 10.0) -> None:
        import imageio.v2 as imageio

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = imageio.get_writer(
            str(self.path), fps=fps, codec="libx264", quality=7, macro_block_size=2, ffmpeg_log_level="error"
        )
        self.frames = 0

    def write(self, frame: np.ndarray) -> None:
        self._writer.append_data(np.ascontiguousarray(frame))
        self.frames += 1

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
