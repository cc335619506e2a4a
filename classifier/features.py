"""Where the eye looks, and what it sees there: colour proposals and window features.

Two stages, because a support vector machine over every window of an image pyramid costs
about 9 ms an image for one class (measured 2026-12-13) and the eye answers for several.
**Proposals**: a target's bands are one saturated colour (sim/looks.py); its chroma plane
(that colour minus the larger of the other two) lights up on them and hardly anywhere
else, and a vertical closing joins the bands into one blob.  Each blob of a colour is a
proposal, with where the post's banded part would be if it were one: the window to
classify.  **Features** of a window, resized to 16 x 32 pixels: OpenCV HOG descriptors of
the gray image and of each chroma plane, and each chroma plane's mean (colour tells the
classes apart; HOG's block normalisation takes the contrast away).  Distractors,
obstacles and a partly hidden post make proposals too: the SVM decides
(classifier/recognizer.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from sim.looks import TARGET_NAMES
from sim.robot import CAMERA_HFOV_DEG
from sim.world import TARGET_BAND_M, TARGET_BANDS

TARGET_BANDS_HEIGHT_M = TARGET_BANDS * TARGET_BAND_M  # the coloured and white part of the post
# The blob is the coloured bands: the lowest band is coloured, the highest white, so it
# spans all but one band of the banded part.
BLOB_TO_BANDS = TARGET_BANDS / (TARGET_BANDS - 1)

WINDOW_W, WINDOW_H = 16, 32
RGB_INDEX = {"red": 0, "green": 1, "blue": 2}
CHROMA_THRESHOLD = 45  # of 255: a target's band is 80-170 under the scenes' lights, the
#                        floor, obstacles and white bands under 25 (data/images, measured)
# Vertical closing joins a post's bands across the white band between them: a band is
# 0.05 m, 38 px at 0.35 m (a robot stopping at its 0.5 m reach has its eyes about
# 0.1 m nearer; the data set looks from 0.35 m) with a 62-degree eye.
CLOSING_KERNEL = np.ones((41, 3), np.uint8)
MIN_BLOB_HEIGHT_PX = 6  # a post 4 m away is 30 px tall; less than this is noise
MIN_BLOB_PIXELS = 12
MIN_BANDS = 2  # coloured bands a column must cross to be a post's (it has four)
SPAN_GAP_PX = 2  # columns missing from a post's run (noise) that do not split it
MIN_SPAN_PX = 2  # a post 4 m away is 13 px wide; a narrower run is an edge of one
WINDOW_SCALES = (0.9, 1.0, 1.12)  # the banded part's height from the blob's, +-10 %
FEATURE_CHANNELS = ("gray", *TARGET_NAMES)
COLOUR_FEATURE_SCALE = 4.0  # the means, in [0, 1], weigh like a few HOG entries


def _hog() -> cv2.HOGDescriptor:
    return cv2.HOGDescriptor((WINDOW_W, WINDOW_H), (8, 8), (4, 4), (4, 4), 9)


HOG = _hog()
HOG_DIM = HOG.getDescriptorSize()
FEATURE_DIM = len(FEATURE_CHANNELS) * HOG_DIM + len(TARGET_NAMES)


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


def chroma(image: np.ndarray, colour: str) -> np.ndarray:
    """`colour` minus the larger of the other two channels, saturated at 0 (uint8)."""
    index = RGB_INDEX[colour]
    others = [image[:, :, i] for i in range(3) if i != index]
    return cv2.subtract(np.ascontiguousarray(image[:, :, index]), cv2.max(*others))


# ---------------------------------------------------------------- proposals


@dataclass(frozen=True)
class Proposal:
    """A blob of one colour and the window where a post's banded part would be."""

    colour: str
    blob: tuple[int, int, int, int]  # x0, y0, x1, y1 of the coloured pixels
    centre_x: float  # the post's centre column, allowing for a frame edge cutting it
    window: tuple[float, float, float, float]  # x0, y0, x1, y1: the banded part, 1:2


def proposals(image: np.ndarray, colours=TARGET_NAMES) -> list[Proposal]:
    """Every striped blob of each colour's chroma plane, largest first per colour."""
    check_image(image)
    found = []
    for colour in colours:
        mask = cv2.threshold(chroma(image, colour), CHROMA_THRESHOLD, 1, cv2.THRESH_BINARY)[1]
        if not mask.any():
            continue
        closed = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, CLOSING_KERNEL)
        count, _, stats, _ = cv2.connectedComponentsWithStats(closed, connectivity=8)
        spans = []
        for i in range(1, count):
            if stats[i, cv2.CC_STAT_HEIGHT] >= MIN_BLOB_HEIGHT_PX \
                    and stats[i, cv2.CC_STAT_AREA] >= MIN_BLOB_PIXELS:
                spans += _striped_spans(mask, stats[i])
        spans.sort(key=lambda box: -(box[2] - box[0]) * (box[3] - box[1]))
        found += [_proposal(colour, box, image.shape[1]) for box in spans]
    return found


def _striped_spans(mask: np.ndarray, stat: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Within one closed blob, the runs of columns that cross at least MIN_BANDS bands of
    colour: a post's (a box of the same colour, which the closing may have joined to it,
    is one band from top to bottom); each as the box of its coloured pixels."""
    x0, y0 = int(stat[cv2.CC_STAT_LEFT]), int(stat[cv2.CC_STAT_TOP])
    x1, y1 = x0 + int(stat[cv2.CC_STAT_WIDTH]), y0 + int(stat[cv2.CC_STAT_HEIGHT])
    block = mask[y0:y1, x0:x1]
    bands = block[0].astype(np.int32) + np.count_nonzero(np.diff(block, axis=0) == 1, axis=0)
    striped = np.flatnonzero(bands >= MIN_BANDS)
    if striped.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(striped) > SPAN_GAP_PX + 1)
    spans = []
    for first, last in zip(np.r_[0, breaks + 1], np.r_[breaks, striped.size - 1], strict=True):
        left, right = int(striped[first]), int(striped[last]) + 1
        if right - left < MIN_SPAN_PX:
            continue
        top, bottom = _banded_rows(block[:, left:right])
        spans.append((x0 + left, y0 + top, x0 + right, y0 + bottom))
    return spans


def _banded_rows(columns: np.ndarray) -> tuple[int, int]:
    """The rows from a post's top coloured band to its lowest: the runs of rows coloured
    across most of its columns, where a first or last run more than twice the others'
    length (something of the same colour behind, joined to the band) is cut to theirs."""
    coloured = np.r_[0, (columns.mean(axis=1) >= 0.5).astype(np.int8), 0]
    edges = np.flatnonzero(np.diff(coloured))
    runs = list(zip(edges[::2], edges[1::2], strict=True))  # [start, end) of each band
    if not runs:
        rows = np.flatnonzero(columns.any(axis=1))
        return int(rows[0]), int(rows[-1]) + 1
    if len(runs) >= 3:
        band = float(np.median([end - start for start, end in runs[1:-1]]))
        (first_start, first_end), (last_start, last_end) = runs[0], runs[-1]
        if first_end - first_start > 2 * band:
            runs[0] = (int(first_end - band), first_end)
        if last_end - last_start > 2 * band:
            runs[-1] = (last_start, int(last_start + band))
    return int(runs[0][0]), int(runs[-1][1])


def _proposal(colour: str, blob: tuple[int, int, int, int], image_width: int) -> Proposal:
    x0, y0, x1, y1 = blob
    height = (y1 - y0) * BLOB_TO_BANDS
    width = height * WINDOW_W / WINDOW_H
    centre = (x0 + x1) / 2
    if x1 - x0 < 0.8 * width:  # narrower than a post: the frame's edge may cut it
        if x0 == 0:
            centre = x1 - width / 2
        elif x1 == image_width:
            centre = x0 + width / 2
    return Proposal(colour, (x0, y0, x1, y1), centre,
                    (centre - width / 2, y1 - height, centre + width / 2, y1))


def proposal_windows(proposal: Proposal) -> list[tuple[float, float, float, float]]:
    """The windows classified for a proposal: its banded part at WINDOW_SCALES, each
    standing on the blob's bottom (the lowest band is the lowest coloured pixel)."""
    _, y0, _, y1 = proposal.window
    height, cx = y1 - y0, proposal.centre_x
    windows = []
    for scale in WINDOW_SCALES:
        h = height * scale
        w = h * WINDOW_W / WINDOW_H
        windows.append((cx - w / 2, y1 - h, cx + w / 2, y1))
    return windows


# ---------------------------------------------------------------- features


def crop_window(image: np.ndarray, box: tuple[float, float, float, float]) -> np.ndarray:
    """The box's pixels (the frame's edge replicated where it reaches past it), resized
    to WINDOW_W x WINDOW_H."""
    height, width = image.shape[:2]
    x0, y0 = round(box[0]), round(box[1])
    x1, y1 = max(round(box[2]), x0 + 1), max(round(box[3]), y0 + 2)
    pad = max(0, -x0, -y0, x1 - width, y1 - height)
    if pad:
        image = cv2.copyMakeBorder(image, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
        x0, y0, x1, y1 = x0 + pad, y0 + pad, x1 + pad, y1 + pad
    crop = image[y0:y1, x0:x1]
    interpolation = cv2.INTER_AREA if crop.shape[0] > WINDOW_H else cv2.INTER_LINEAR
    return cv2.resize(crop, (WINDOW_W, WINDOW_H), interpolation=interpolation)


def window_features(window: np.ndarray) -> np.ndarray:
    """The features of one RGB window of WINDOW_W x WINDOW_H (crop_window's)."""
    gray = cv2.cvtColor(window, cv2.COLOR_RGB2GRAY)
    planes = [chroma(window, colour) for colour in TARGET_NAMES]
    means = [float(plane.mean()) / 255.0 * COLOUR_FEATURE_SCALE for plane in planes]
    return np.concatenate([HOG.compute(gray).ravel(),
                           *(HOG.compute(plane).ravel() for plane in planes),
                           np.asarray(means, dtype=np.float32)])


def features_of(image: np.ndarray, boxes) -> np.ndarray:
    """n x FEATURE_DIM float32: the features of each box of `image`."""
    if not len(boxes):
        return np.zeros((0, FEATURE_DIM), dtype=np.float32)
    return np.stack([window_features(crop_window(image, box)) for box in boxes])


# ---------------------------------------------------------------- geometry


def focal_px(width: int, hfov_deg: float = CAMERA_HFOV_DEG) -> float:
    return (width / 2) / math.tan(math.radians(hfov_deg) / 2)


def range_m(window_height_px: float, width: int, hfov_deg: float = CAMERA_HFOV_DEG) -> float:
    """The target's distance from the height of its banded part, by the pinhole model
    (TARGET_BANDS_HEIGHT_M tall).  A monocular estimate; its error on the held-out
    images is in `qbo train`'s report."""
    return TARGET_BANDS_HEIGHT_M * focal_px(width, hfov_deg) / window_height_px


def bearing_deg(x_centre: float, width: int, hfov_deg: float = CAMERA_HFOV_DEG) -> float:
    """Degrees from the camera axis of an image column, counter-clockwise (left) positive."""
    return math.degrees(math.atan((width / 2 - x_centre) / focal_px(width, hfov_deg)))
