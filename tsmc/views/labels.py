"""Where the labels of scattered points go so that none covers another, a point or a line.

matplotlib measures text only when it draws: the boxes here are estimates in points [pt],
from the axes' lower left corner.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

Box = tuple[float, float, float, float]
"""A rectangle (x0, y0, x1, y1) [pt]."""

Offset = tuple[float, float, str, str]
"""Where a label goes from its point: dx, dy [pt] and its alignment (ha, va)."""

# Where a label may go around its point: offset [pt] and alignment, nearest first.
_AROUND: list[Offset] = [
    (dx * r, dy * r, ha, va)
    for r in (7.0, 14.0, 24.0, 36.0, 50.0)
    for dx, dy, ha, va in (
        (1, 0, "left", "center"),
        (-1, 0, "right", "center"),
        (0, 1, "center", "bottom"),
        (0, -1, "center", "top"),
        (1, 1, "left", "bottom"),
        (-1, 1, "right", "bottom"),
        (1, -1, "left", "top"),
        (-1, -1, "right", "top"),
    )
]


def _label_box(x: float, y: float, offset: Offset, width: float, height: float) -> Box:
    """The box of a label of ``width`` × ``height`` put at ``offset`` from its point (x, y)."""
    dx, dy, ha, va = offset
    x0 = x + dx - {"left": 0.0, "center": width / 2, "right": width}[ha]
    y0 = y + dy - {"bottom": 0.0, "center": height / 2, "top": height}[va]
    return (x0, y0, x0 + width, y0 + height)


def _overlap(a: Box, b: Box) -> bool:
    """Whether two boxes overlap (touching is not overlapping)."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _place_labels(
    points: Sequence[tuple[float, float]],
    labels: Sequence[str],
    size: tuple[float, float],
    font: float = 8.0,
    avoid: Iterable[Box] = (),
) -> list[Offset]:
    """Offsets for the labels of scattered points such that no label covers another.

    Greedy: each label in turn takes the first place of :data:`_AROUND` where its box stays
    inside the axes and overlaps no label placed before, no point and no box of ``avoid``
    (x0, y0, x1, y1: a line's). ``points`` are in points [pt] from the axes' lower left
    corner, ``size`` is the axes' size [pt]. Text boxes are estimated (0.6 em a character):
    matplotlib measures text only when it draws.
    """
    taken = [(x - 5, y - 5, x + 5, y + 5) for x, y in points] + list(avoid)  # the markers
    offsets = []
    for (x, y), label in zip(points, labels, strict=True):
        width, height = 0.6 * font * len(label) + 2, font + 3
        for offset in _AROUND:
            box = _label_box(x, y, offset, width, height)
            inside = box[0] >= 0 and box[1] >= 0 and box[2] <= size[0] and box[3] <= size[1]
            if inside and not any(_overlap(box, other) for other in taken):
                break
        else:
            offset = _AROUND[0]
            box = _label_box(x, y, offset, width, height)
        taken.append(box)
        offsets.append(offset)
    return offsets
