"""Window features and the sliding-window scan over an image pyramid.

A window is 16 x 32 pixels (the target's striped part is about twice as tall as it
is wide).  Its features are OpenCV HOG descriptors of chosen channels: `gray`, and
`red` (R - max(G, B): the target's red bands light up, grey floor and brown boxes do
not).  Which channels, is chosen by measurement in the training report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from sim.robot import CAMERA_HFOV_DEG
from sim.world import TARGET_BAND_M, TARGET_BANDS

TARGET_BANDS_HEIGHT_M = TARGET_BANDS * TARGET_BAND_M  # the red and white part of the post

WINDOW_W, WINDOW_H = 16, 32
STRIDE = 4
# Scales of the pyramid: a 0.4 m striped part fills the 32-pixel window at about
# 3.8 m (scale 1.05) down to 0.6 m (scale 0.16), for a 320 x 240 eye image.
SCALES = (1.05, 0.8, 0.6, 0.46, 0.35, 0.27, 0.21, 0.16)
# Window centres searched, in rows of the full image: the target stands at the eye's
# height (0.45 m vs 0.415 m), so with the head level it appears near the middle row,
# a little above it when near.  Rows 80-145 of 240 hold it from 0.5 m to the horizon.
ROW_RANGE = (80, 145)
CHANNELS = ("gray", "red")


def _hog() -> cv2.HOGDescriptor:
    return cv2.HOGDescriptor((WINDOW_W, WINDOW_H), (8, 8), (4, 4), (4, 4), 9)


HOG = _hog()
HOG_DIM = HOG.getDescriptorSize()


def check_image(image: np.ndarray) -> None:
    """Raise ValueError naming what is wrong unless `image` is an H x W x 3 uint8 RGB array."""
    if not isinstance(image, np.ndarray):
        raise ValueError(f"image must be a numpy array, not {type(image).__name__}")
    if image.dtype != np.uint8:
        raise ValueError(f"image must be uint8, not {image.dtype}")
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"image must be H x W x 3 (RGB), not shape {image.shape}")
    if image.shape[0] < WINDOW_H or image.shape[1] < WINDOW_W:
        raise ValueError(f"image {image.shape[1]}x{image.shape[0]} is smaller than one "
                         f"{WINDOW_W}x{WINDOW_H} window")


def channel_images(image: np.ndarray, channels: tuple[str, ...]) -> list[np.ndarray]:
    planes = []
    for name in channels:
        if name == "gray":
            planes.append(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
        elif name == "red":
            r = image[:, :, 0].astype(np.int16)
            other = np.maximum(image[:, :, 1], image[:, :, 2]).astype(np.int16)
            planes.append(np.clip(r - other, 0, 255).astype(np.uint8))
        else:
            raise ValueError(f"unknown feature channel {name!r}; known: {CHANNELS}")
    return planes


def window_features(window: np.ndarray, channels: tuple[str, ...]) -> np.ndarray:
    """Features of one RGB window, resized to WINDOW_W x WINDOW_H."""
    if window.shape[:2] != (WINDOW_H, WINDOW_W):
        window = cv2.resize(window, (WINDOW_W, WINDOW_H), interpolation=cv2.INTER_AREA)
    return np.concatenate([HOG.compute(plane).ravel()
                           for plane in channel_images(window, channels)])


@dataclass
class Windows:
    """All windows of one image: features and where each window is in the full image."""

    features: np.ndarray  # n x d float32
    boxes: np.ndarray  # n x 4 (x0, y0, x1, y1), full-image pixels


def strips(image: np.ndarray, scales, row_range):
    """Per pyramid scale: (scale, the strip of rows searched, its top row in the scaled
    image, rows and columns of windows in it); scales too small for a window are skipped."""
    check_image(image)
    for scale in scales:
        resized = cv2.resize(image, None, fx=scale, fy=scale,
                             interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
        height, width = resized.shape[:2]
        top = max(0, int(row_range[0] * scale) - WINDOW_H // 2)
        bottom = min(height, math.ceil(row_range[1] * scale) + WINDOW_H // 2)
        if bottom - top < WINDOW_H or width < WINDOW_W:
            continue
        yield (scale, resized[top:bottom], top, (bottom - top - WINDOW_H) // STRIDE + 1,
               (width - WINDOW_W) // STRIDE + 1)


def scan(image: np.ndarray, channels: tuple[str, ...], scales=SCALES,
         row_range=ROW_RANGE) -> Windows:
    """Every window of the pyramid whose centre row is in row_range (full-image rows)."""
    feats, boxes = [], []
    for scale, strip, top, n_rows, n_cols in strips(image, scales, row_range):
        per_channel = [HOG.compute(plane, (STRIDE, STRIDE)).reshape(n_rows, n_cols, HOG_DIM)
                       for plane in channel_images(strip, channels)]
        feats.append(np.concatenate(per_channel, axis=2).reshape(n_rows * n_cols, -1))
        rows, cols = np.meshgrid(np.arange(n_rows), np.arange(n_cols), indexing="ij")
        x0 = cols.ravel() * STRIDE / scale
        y0 = (top + rows.ravel() * STRIDE) / scale
        boxes.append(np.stack([x0, y0, x0 + WINDOW_W / scale, y0 + WINDOW_H / scale], axis=1))
    return Windows(np.concatenate(feats), np.concatenate(boxes))


@dataclass
class ScoreMap:
    """A linear model's score for every window of one pyramid scale."""

    scores: np.ndarray  # n_rows x n_cols
    scale: float
    top: int  # first row of the strip, in the scaled image


_STRIP_HOGS: dict[tuple[int, int], cv2.HOGDescriptor] = {}


def strip_blocks(plane: np.ndarray) -> np.ndarray:
    """HOG blocks of a whole strip as a grid: (blocks across, blocks down, 36).

    OpenCV orders a descriptor's blocks column by column; a window's blocks are the
    same numbers as the strip's blocks under it, so one strip descriptor gives every
    window's (checked exactly in tests/test_recognizer.py).
    """
    height, width = plane.shape
    size = (8 + (width - 8) // STRIDE * STRIDE, 8 + (height - 8) // STRIDE * STRIDE)
    hog = _STRIP_HOGS.get(size)
    if hog is None:
        hog = _STRIP_HOGS[size] = cv2.HOGDescriptor(size, (8, 8), (4, 4), (4, 4), 9)
    across, down = (size[0] - 8) // STRIDE + 1, (size[1] - 8) // STRIDE + 1
    # the whole plane, not a crop: the gradients at the window's edge need the pixels
    # beyond it; the plane is less than a stride larger, so this is one descriptor
    return hog.compute(plane)[:across * down * 36].reshape(across, down, 36)


def score_maps(image: np.ndarray, channels: tuple[str, ...], weights: np.ndarray, bias: float,
               scales=SCALES, row_range=ROW_RANGE) -> list[ScoreMap]:
    """The linear score `features @ weights + bias` of every window that `scan` makes,
    without building the features: per block, then summed over each window's blocks."""
    blocks_across = (WINDOW_W - 8) // STRIDE + 1
    blocks_down = (WINDOW_H - 8) // STRIDE + 1
    templates = weights.reshape(len(channels), blocks_across, blocks_down, 36)
    maps = []
    for scale, strip, top, n_rows, n_cols in strips(image, scales, row_range):
        total = np.full((n_cols, n_rows), bias, dtype=np.float32)
        for plane, template in zip(channel_images(strip, channels), templates, strict=True):
            per_block = np.tensordot(strip_blocks(plane), template, axes=([2], [2]))
            for bx in range(blocks_across):
                for by in range(blocks_down):
                    total += per_block[bx:bx + n_cols, by:by + n_rows, bx, by]
        maps.append(ScoreMap(total.T, scale, top))
    return maps


def window_box(score_map: ScoreMap, row: int, col: int) -> tuple[float, float, float, float]:
    """A window of a score map, in full-image pixels."""
    x0 = col * STRIDE / score_map.scale
    y0 = (score_map.top + row * STRIDE) / score_map.scale
    return x0, y0, x0 + WINDOW_W / score_map.scale, y0 + WINDOW_H / score_map.scale


def range_m(box_height_px: float, width: int, hfov_deg: float = CAMERA_HFOV_DEG) -> float:
    """The target's distance from the height of its window, by the pinhole model: the
    window is trained to frame the banded part of the post (TARGET_BANDS_HEIGHT_M).
    A monocular estimate: median error 13 % on the held-out images (measured 2026-12-13)."""
    focal = (width / 2) / math.tan(math.radians(hfov_deg) / 2)
    return TARGET_BANDS_HEIGHT_M * focal / box_height_px


def bearing_deg(x_centre: float, width: int, hfov_deg: float = CAMERA_HFOV_DEG) -> float:
    """Degrees from the camera axis of an image column, counter-clockwise (left) positive."""
    focal = (width / 2) / math.tan(math.radians(hfov_deg) / 2)
    return math.degrees(math.atan((width / 2 - x_centre) / focal))
