"""Where the labels of scattered points go so that none covers another, a point or a line.

Boxes are in points [pt] from the axes' lower left corner: the labels' measured sizes where
the caller gives them (matplotlib measures text when it draws), else estimates.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

Box = tuple[float, float, float, float]
"""A rectangle (x0, y0, x1, y1) [pt]."""

Segment = tuple[tuple[float, float], tuple[float, float]]
"""A line from one point to another [pt]."""

Offset = tuple[float, float, str, str]
"""Where a label goes from its point: dx, dy [pt] and its alignment (ha, va)."""

LEADER = 10.0
"""A label this far from its point [pt] or farther has a line to it (:func:`has_leader`)."""

_MARKER = 6.5
"""Half the side of the box a point's marker takes [pt]: a marker of 8 pt with its edge,
and a point and a half of margin."""


def _around() -> list[Offset]:
    """Where a label may go around its point: offset [pt] and alignment, nearest first.

    At each distance, the four sides first, then the diagonals, then the eight directions
    between them; the label's box is aligned to face its point (left of the box to the
    right of the point, and so on).
    """
    angles = (0, 180, 90, 270, 45, 135, 315, 225, 22.5, 157.5, 67.5, 112.5)
    angles += (337.5, 202.5, 292.5, 247.5)
    places = []
    for r in (7.0, 14.0, 24.0, 36.0, 50.0, 66.0, 84.0, 104.0, 126.0):
        for angle in angles:
            c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
            ha = "left" if c > 0.3 else "right" if c < -0.3 else "center"
            va = "bottom" if s > 0.3 else "top" if s < -0.3 else "center"
            places.append((round(r * c, 6), round(r * s, 6), ha, va))
    return places


_AROUND: list[Offset] = _around()
"""Where a label may go around its point, nearest first (see :func:`_around`)."""


def _label_box(x: float, y: float, offset: Offset, width: float, height: float) -> Box:
    """The box of a label of ``width`` × ``height`` put at ``offset`` from its point (x, y)."""
    dx, dy, ha, va = offset
    x0 = x + dx - {"left": 0.0, "center": width / 2, "right": width}[ha]
    y0 = y + dy - {"bottom": 0.0, "center": height / 2, "top": height}[va]
    return (x0, y0, x0 + width, y0 + height)


def _overlap(a: Box, b: Box) -> bool:
    """Whether two boxes overlap (touching is not overlapping)."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _overlap_area(a: Box, b: Box) -> float:
    """The area [pt²] two boxes share (0 if they do not overlap)."""
    width = min(a[2], b[2]) - max(a[0], b[0])
    height = min(a[3], b[3]) - max(a[1], b[1])
    return max(0.0, width) * max(0.0, height)


def _crosses(a: tuple[float, float], b: tuple[float, float], box: Box) -> bool:
    """Whether the segment from ``a`` to ``b`` passes through the inside of ``box``.

    Liang–Barsky clipping: the segment's part inside the box is not empty (touching it is
    not crossing).
    """
    (x0, y0), (x1, y1) = a, b
    dx, dy = x1 - x0, y1 - y0
    low, high = 0.0, 1.0
    for p, q in ((-dx, x0 - box[0]), (dx, box[2] - x0), (-dy, y0 - box[1]), (dy, box[3] - y0)):
        if p == 0:
            if q <= 0:  # parallel to that side and outside it
                return False
        elif p < 0:
            low = max(low, q / p)
        else:
            high = min(high, q / p)
    return low < high


def _segments_cross(a: Segment, b: Segment) -> bool:
    """Whether two segments cross (at a point inside both)."""

    def side(p: tuple[float, float], q: tuple[float, float], r: tuple[float, float]) -> float:
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    return (side(*a, b[0]) * side(*a, b[1]) < 0) and (side(*b, a[0]) * side(*b, a[1]) < 0)


def has_leader(offset: Offset) -> bool:
    """Whether a label at ``offset`` from its point has a line to it: :data:`LEADER` or more."""
    return math.hypot(offset[0], offset[1]) >= LEADER


def _leader(x: float, y: float, offset: Offset, box: Box) -> Segment | None:
    """A label's leader line, from its box's centre to its point, if it has one."""
    if not has_leader(offset):
        return None
    return ((box[0] + box[2]) / 2, (box[1] + box[3]) / 2), (x, y)


# What a label costs where it covers something: per pt² it shares with another label (it
# cannot be read), with a point's marker, with a line; and what its leader line costs where
# it crosses a label (which it makes hard to read), another leader (which makes them hard
# to follow) or another point (a thin line over a marker: the least harm, and often the
# only way out of a cluster).
_ON_LABEL, _ON_POINT, _ON_LINE = 50.0, 10.0, 5.0
_CROSSES_LABEL, _CROSSES_LEADER, _CROSSES_POINT = 400.0, 40.0, 5.0

_ROUNDS = 8
"""The most rounds of moving labels after the greedy placement."""


class _Placed:
    """The labels placed so far, the points and the boxes to avoid: what a label costs."""

    def __init__(self, markers: list[Box], avoid: list[Box]) -> None:
        self.markers, self.avoid = markers, avoid
        self.labels: dict[int, tuple[Box, Segment | None]] = {}

    def cost(self, j: int, box: Box, leader: Segment | None) -> float:
        """What label ``j`` at ``box`` with ``leader`` costs beside the others [pt²].

        What it covers (area: labels, markers, lines) and what crosses (its leader over
        labels, points and leaders; the others' leaders over it). Symmetric in two labels:
        moving a label to its cheapest place lowers the total.
        """
        others = [placed for k, placed in self.labels.items() if k != j]
        cost = _ON_LABEL * sum(_overlap_area(box, other) for other, _ in others)
        cost += _ON_POINT * sum(_overlap_area(box, other) for other in self.markers)
        cost += _ON_LINE * sum(_overlap_area(box, other) for other in self.avoid)
        cost += _CROSSES_LABEL * sum(_crosses(*line, box) for _, line in others if line)
        if leader is not None:
            points = [m for k, m in enumerate(self.markers) if k != j]
            cost += _CROSSES_POINT * sum(_crosses(*leader, m) for m in points)
            cost += _CROSSES_LABEL * sum(_crosses(*leader, other) for other, _ in others)
            cost += _CROSSES_LEADER * sum(
                _segments_cross(leader, line) for _, line in others if line
            )
        return cost

    def best(
        self,
        j: int,
        point: tuple[float, float],
        label: tuple[float, float],
        size: tuple[float, float],
    ) -> tuple[float, Offset]:
        """Label ``j``'s cheapest place inside the axes of ``size``, nearest first; its cost.

        The nearest place, inside or not, if none is inside.
        """
        (x, y), (width, height) = point, label
        best: tuple[float, Offset] | None = None
        for offset in _AROUND:
            box = _label_box(x, y, offset, width, height)
            if not (box[0] >= 0 and box[1] >= 0 and box[2] <= size[0] and box[3] <= size[1]):
                continue
            cost = self.cost(j, box, _leader(x, y, offset, box))
            if best is None or cost < best[0]:
                best = (cost, offset)
            if cost == 0:
                break
        return (0.0, _AROUND[0]) if best is None else best

    def put(
        self, j: int, point: tuple[float, float], label: tuple[float, float], offset: Offset
    ) -> None:
        """Place label ``j`` (of ``label``'s size) at ``offset`` from its ``point``."""
        box = _label_box(*point, offset, *label)
        self.labels[j] = (box, _leader(*point, offset, box))


def _crowding(points: Sequence[tuple[float, float]], radius: float = 40.0) -> list[int]:
    """The points' indices, those with the most neighbours within ``radius`` [pt] first."""
    near = [sum(math.hypot(x - u, y - v) < radius for u, v in points) for x, y in points]
    return sorted(range(len(points)), key=lambda k: -near[k])


def _place_labels(
    points: Sequence[tuple[float, float]],
    labels: Sequence[str],
    size: tuple[float, float],
    font: float = 8.0,
    avoid: Iterable[Box] = (),
    sizes: Sequence[tuple[float, float]] | None = None,
) -> list[Offset]:
    """Offsets for the labels of scattered points such that no label covers another.

    A label's place costs what it covers and what its leader line (a label :data:`LEADER`
    or more from its point has one) crosses (:meth:`_Placed.cost`): no cost if its box is
    inside the axes and covers no other label, no point (its own included) and no box of
    ``avoid`` (x0, y0, x1, y1: a line's), and its leader crosses no other point, label or
    leader. Greedy, the most crowded points first, each label at its cheapest place of
    :data:`_AROUND` (nearest first); then, while some label costs and a round moves one,
    each label that costs is moved to its cheapest place given the others (a label that
    took the near places round a cluster's point gives way to a leader out of it).

    Args:
        points: the points [pt] from the axes' lower left corner.
        labels: each point's label.
        size: the axes' size [pt].
        font: the labels' font size [pt], to estimate a box that ``sizes`` does not give
            (0.6 em a character).
        avoid: boxes that no label may cover [pt].
        sizes: each label's measured width and height [pt]; None: estimated.

    Returns:
        Each label's offset, in the order of ``points``.
    """
    markers = [(x - _MARKER, y - _MARKER, x + _MARKER, y + _MARKER) for x, y in points]
    placed = _Placed(markers, list(avoid))
    if sizes is None:
        sizes = [(0.6 * font * len(label) + 2, font + 3) for label in labels]
    offsets: dict[int, Offset] = {}
    order = _crowding(points)
    for j in order:
        offsets[j] = placed.best(j, points[j], sizes[j], size)[1]
        placed.put(j, points[j], sizes[j], offsets[j])
    for _ in range(_ROUNDS):
        moved = False
        for j in order:
            now = placed.cost(j, *placed.labels[j])
            if now == 0:
                continue
            cost, offset = placed.best(j, points[j], sizes[j], size)
            if offset != offsets[j] and cost < now:
                offsets[j], moved = offset, True
                placed.put(j, points[j], sizes[j], offset)
        if not moved:
            break
    return [offsets[j] for j in range(len(points))]
