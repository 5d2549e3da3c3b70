"""The one drawing module: pictures of what the cell saw, drawn on the camera's image (BGR).

- :func:`draw_projection`: the reference's ``/gesture_projection`` and ``point --annotate``:
  the board's outline, every person's skeleton (the operator marked), each arm's ray from its
  origin joint through the wrist to the board, the hit, why an arm gave no hit, and the gesture
  points. ``run``'s viewer image and the ROS gesturing node draw it too.
- :func:`draw_calibration`: ``calibrate ... --annotate``: the markers found with their ids,
  the four corners by name, the board's outline and the planarity residual.
- :func:`draw_operator_calibration`: ``calibrate operator --annotate``: the board from above,
  the printed targets, where each careful gesture landed before and after the fitted
  correction, per arm.
- :func:`draw_outcome`: the demo's board picture: the place areas, what the operator meant
  beside what was selected, what the robot moved, and which side is the operator's right.

Every picture carries a legend of the marks it uses; labels sit on a dark box so that they
read on any background.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from app.cell import CellConfig
from app.runtime.assembly import assemble_front
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.keypoints import Pose2D
from modalities.refinery import GesturePoint, PersonFrame
from modalities.workplane import CORNER_NAMES, Workplane
from skills.events import EventLog
from skills.perception import PerceptionFrame

Image = NDArray[np.uint8]
Colour = tuple[int, int, int]
XY = tuple[float, float]
ToPixel = Callable[[XY], tuple[int, int]]

ARM_COLOURS: dict[str, Colour] = {"right": (60, 60, 230), "left": (230, 120, 40)}  # BGR: red, blue
BOARD: Colour = (40, 200, 40)
OPERATOR: Colour = (0, 215, 255)  # amber
OTHER: Colour = (190, 190, 190)
WHITE: Colour = (255, 255, 255)
HAND: Colour = (200, 200, 90)  # BGR: pale teal, the robot's hand
FONT = cv2.FONT_HERSHEY_SIMPLEX
MIN_CONFIDENCE = 0.3  # keypoints below this are not drawn (the refinery does not use them either)
LIMBS = (("right_shoulder", "left_shoulder"), ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"),
         ("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"), ("right_shoulder", "right_hip"),
         ("left_shoulder", "left_hip"), ("right_hip", "left_hip"), ("right_hip", "right_knee"),
         ("right_knee", "right_ankle"), ("left_hip", "left_knee"), ("left_knee", "left_ankle"),
         ("neck", "nose"), ("nose", "right_eye"), ("nose", "left_eye"))  # fmt: skip


def px(intrinsics: CameraIntrinsics, p_camera: Iterable[float]) -> tuple[int, int] | None:
    """The pixel of a camera-frame point (metres), or None behind the camera or far outside."""
    p = np.asarray(list(p_camera), dtype=np.float64)
    if not np.all(np.isfinite(p)) or p[2] <= 1e-6:
        return None
    uv = intrinsics.project(p)
    if not np.all(np.isfinite(uv)) or np.any(np.abs(uv) > 1e5):
        return None
    return round(float(uv[0])), round(float(uv[1]))


def label(image: Image, text: str, at: tuple[int, int], colour: Colour = WHITE, scale: float = 0.5) -> None:
    """``text`` with its top-left corner at ``at``, on a dark box, kept inside the image."""
    (w, h), base = cv2.getTextSize(text, FONT, scale, 1)
    x = min(max(at[0], 0), max(image.shape[1] - w - 6, 0))
    y = min(max(at[1], 0), max(image.shape[0] - h - base - 6, 0))
    overlay = image[y : y + h + base + 6, x : x + w + 6]
    overlay[:] = (overlay * 0.35).astype(np.uint8)
    cv2.putText(image, text, (x + 3, y + h + 3), FONT, scale, colour, 1, cv2.LINE_AA)


@dataclass(frozen=True)
class Mark:
    """One line of a legend: how the mark looks and what it means."""

    kind: str  # line, arrow, dot, ring, cross, x, diamond, box, text
    colour: Colour
    text: str


def legend_height(marks: Sequence[Mark], scale: float = 0.5) -> int:
    return round(26 * scale / 0.5) * len(marks) + 10


def legend(image: Image, marks: Sequence[Mark], corner: str = "top-left", scale: float = 0.5) -> None:
    """A box listing ``marks`` in a ``corner`` of the image (top-left or bottom-left)."""
    if not marks:
        return
    row = round(26 * scale / 0.5)
    width = max(cv2.getTextSize(m.text, FONT, scale, 1)[0][0] for m in marks) + 60
    height = legend_height(marks, scale)
    x0 = 8
    y0 = 8 if corner == "top-left" else image.shape[0] - height - 8
    region = image[y0 : y0 + height, x0 : x0 + width]
    region[:] = (region * 0.3).astype(np.uint8)
    for i, m in enumerate(marks):
        y = y0 + 8 + i * row + row // 2
        a, b = (x0 + 8, y), (x0 + 40, y)
        if m.kind == "line":
            cv2.line(image, a, b, m.colour, 2, cv2.LINE_AA)
        elif m.kind == "arrow":
            cv2.arrowedLine(image, a, b, m.colour, 2, cv2.LINE_AA, tipLength=0.35)
        elif m.kind == "dot":
            cv2.circle(image, (x0 + 24, y), 6, m.colour, -1, cv2.LINE_AA)
        elif m.kind == "ring":
            cv2.circle(image, (x0 + 24, y), 8, m.colour, 2, cv2.LINE_AA)
        elif m.kind == "cross":
            _cross(image, (x0 + 24, y), m.colour)
        elif m.kind == "x":
            cv2.drawMarker(image, (x0 + 24, y), m.colour, cv2.MARKER_TILTED_CROSS, 14, 2, cv2.LINE_AA)
        elif m.kind == "diamond":
            cv2.drawMarker(image, (x0 + 24, y), m.colour, cv2.MARKER_DIAMOND, 16, 2, cv2.LINE_AA)
        elif m.kind == "box":
            cv2.rectangle(image, (x0 + 12, y - 7), (x0 + 36, y + 7), m.colour, 2, cv2.LINE_AA)
        cv2.putText(image, m.text, (x0 + 50, y + 5), FONT, scale, m.colour if m.kind == "text" else WHITE, 1,
                    cv2.LINE_AA)  # fmt: skip


def depth_picture(depth: DepthImage) -> Image:
    """A depth image to draw on (BGR): near light, far dark, the 1st-99th percentile spread
    over the grey levels; no depth black."""
    metres = depth.data.astype(np.float64) * depth.scale_m
    seen = metres[metres > 0]
    near, far = (float(np.percentile(seen, 1)), float(np.percentile(seen, 99))) if seen.size else (0.0, 1.0)
    grey = np.clip(255 * (far - metres) / max(far - near, 1e-6), 0, 255).astype(np.uint8)
    grey[metres <= 0] = 0
    return np.asarray(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR), dtype=np.uint8)


@dataclass(frozen=True)
class Shape:
    """One mark of a picture, in image pixels: what :func:`render` draws with OpenCV and a
    recording writes as ``foxglove.ImageAnnotations`` (:func:`app.runtime.foxglove.image_annotations`),
    so the camera panel of Foxglove shows what the picture shows.

    ``kind``: ``line`` (a polyline through ``points``; ``closed``), ``arrow`` (two points),
    ``circle`` (at ``points[0]``, ``radius`` px; ``filled``), ``text`` (its top-left corner at
    ``points[0]``, on a dark box; ``scale`` as OpenCV's)."""

    kind: str
    points: tuple[tuple[int, int], ...]
    colour: Colour
    thickness: int = 2
    radius: float = 0.0
    filled: bool = False
    closed: bool = False
    text: str = ""
    scale: float = 0.5


def render(image: Image, shapes: Sequence[Shape]) -> None:
    """Draws ``shapes`` on ``image`` in place, in order."""
    for sh in shapes:
        if sh.kind == "line":
            cv2.polylines(image, [np.array(sh.points, dtype=np.int32)], sh.closed, sh.colour, sh.thickness, cv2.LINE_AA)
        elif sh.kind == "arrow":
            a, b = sh.points
            cv2.arrowedLine(image, a, b, sh.colour, sh.thickness, cv2.LINE_AA, tipLength=_tip(a, b))
        elif sh.kind == "circle":
            cv2.circle(image, sh.points[0], round(sh.radius), sh.colour, -1 if sh.filled else sh.thickness, cv2.LINE_AA)
        elif sh.kind == "text":
            label(image, sh.text, sh.points[0], sh.colour, sh.scale)


def board_shapes(workplane: Workplane, intrinsics: CameraIntrinsics, colour: Colour = BOARD) -> list[Shape]:
    """The board's outline (the calibrated corners); none when a corner is not in view."""
    corners = [px(intrinsics, c) for c in workplane.corners_camera]
    if any(c is None for c in corners):
        return []
    return [Shape("line", tuple(c for c in corners if c is not None), colour, closed=True)]


def draw_board(image: Image, workplane: Workplane, intrinsics: CameraIntrinsics, colour: Colour = BOARD) -> bool:
    """The board's outline (the calibrated corners); False when a corner is not in view."""
    shapes = board_shapes(workplane, intrinsics, colour)
    render(image, shapes)
    return bool(shapes)


def skeleton_shapes(pose: Pose2D, colour: Colour, min_confidence: float = MIN_CONFIDENCE) -> list[Shape]:
    """A 2-D pose's limbs and joints (the right side's joints red, the left's blue)."""
    k = pose.keypoints

    def seen(name: str) -> tuple[int, int] | None:
        i = pose.layout.index(name)
        if i is None or k[i, 2] < min_confidence or not np.all(np.isfinite(k[i, :2])) or k[i, 0] < 0:
            return None
        return round(float(k[i, 0])), round(float(k[i, 1]))

    out = []
    for a, b in LIMBS:
        pa, pb = seen(a), seen(b)
        if pa and pb:
            out.append(Shape("line", (pa, pb), colour))
    for name in sorted({n for limb in LIMBS for n in limb}):
        p = seen(name)
        if p:
            side = ARM_COLOURS["right"] if name.startswith("right") else ARM_COLOURS["left"] if name.startswith(
                "left") else colour  # fmt: skip
            out.append(Shape("circle", (p,), side, radius=4, filled=True))
    return out


def draw_skeleton(image: Image, pose: Pose2D, colour: Colour, min_confidence: float = MIN_CONFIDENCE) -> None:
    """A 2-D pose's limbs and joints (the right side's joints red, the left's blue)."""
    render(image, skeleton_shapes(pose, colour, min_confidence))


def projection_shapes(
    workplane: Workplane,
    intrinsics: CameraIntrinsics,
    people: Sequence[PersonFrame] = (),
    points: Sequence[GesturePoint] = (),
    operator: int | None = None,
    objects: Sequence[tuple[str, str, tuple[float, float]]] = (),
    near_m: float = 0.05,
) -> list[Shape]:
    """What perception saw in one frame, as shapes in the image's pixels: the board, each
    person's skeleton (their pose; the ``operator`` in amber, named), each arm's ray origin ->
    wrist -> hit (an arrow in the arm's colour), the hit (ring) with where it lies and, of
    ``objects`` (id, class, workplane x, y), the one nearest it within ``near_m``, why an arm
    gave none (at its wrist), and the gesture points (filled dots). The labels come last, so
    that no ray crosses one."""
    shapes = board_shapes(workplane, intrinsics)
    labels: list[Shape] = []
    for person in people:
        is_operator = person.person_id == operator
        colour = OPERATOR if is_operator else OTHER
        if person.pose is not None:
            shapes += skeleton_shapes(person.pose, colour)
        shoulders = [p for p in (px(intrinsics, s.origin_camera) for s in person.arms.values()) if p]
        if shoulders:  # between the shoulders, a little below them
            u, v = np.mean(shoulders, axis=0)
            name = f"person {person.person_id}" + (" (operator)" if is_operator else "")
            labels.append(Shape("text", ((round(u) - 45, round(v) + 24),), colour, text=name))
        for arm, sample in person.arms.items():
            arm_colour = ARM_COLOURS.get(arm, OTHER)
            origin, through = px(intrinsics, sample.origin_camera), px(intrinsics, sample.through_camera)
            if sample.dropped is None and origin and through and sample.hit_camera is not None:
                hit = px(intrinsics, sample.hit_camera)
                shapes.append(Shape("line", (origin, through), arm_colour))
                if hit:
                    shapes += [
                        Shape("arrow", (through, hit), arm_colour),
                        Shape("circle", (hit,), arm_colour, radius=9),
                    ]
                    if sample.hit_workplane is not None:
                        x, y = sample.hit_workplane[0], sample.hit_workplane[1]
                        text = f"({x:.3f}, {y:.3f}) m" + _nearest(objects, (x, y), near_m)
                        labels.append(Shape("text", ((hit[0] + 12, hit[1] + 6),), WHITE, text=text, scale=0.45))
                continue
            if sample.dropped is not None:
                at = through or origin or _pose_pixel(person.pose, f"{arm}_wrist") or _pose_pixel(
                    person.pose, f"{arm}_shoulder")  # fmt: skip
                if at is not None:
                    why = f"{arm}: {sample.dropped.value}"
                    labels.append(Shape("text", ((at[0] + 8, at[1] + 4),), WHITE, text=why, scale=0.45))
    for point in points:
        centre = px(intrinsics, point.p_camera)
        if centre:
            shapes += [Shape("circle", (centre,), ARM_COLOURS.get(point.arm, OTHER), radius=7, filled=True),
                       Shape("circle", (centre,), WHITE, thickness=1, radius=7)]  # fmt: skip
    return shapes + labels


def draw_projection(
    image: Image,
    workplane: Workplane,
    intrinsics: CameraIntrinsics,
    people: Sequence[PersonFrame] = (),
    points: Sequence[GesturePoint] = (),
    operator: int | None = None,
    objects: Sequence[tuple[str, str, tuple[float, float]]] = (),
    near_m: float = 0.05,
) -> Image:
    """A copy of ``image`` with :func:`projection_shapes` drawn, and a legend of them."""
    out = image.copy()
    render(out, projection_shapes(workplane, intrinsics, people, points, operator, objects, near_m))
    marks = [Mark("line", BOARD, "board (calibrated corners)")]
    if people:
        marks += [Mark("line", OPERATOR, "operator's skeleton"), Mark("line", OTHER, "another person's")]
        marks += [
            Mark("arrow", ARM_COLOURS["right"], "right arm: shoulder -> wrist -> board"),
            Mark("arrow", ARM_COLOURS["left"], "left arm"),
            Mark("ring", WHITE, "where the ray meets the board (x, y), and the object nearest it"),
        ]
    if points:
        marks.append(Mark("dot", WHITE, "gesture point (mean of the last hits)"))
    if any(s.dropped is not None for person in people for s in person.arms.values()):
        marks.append(Mark("text", WHITE, "arm: reason = no hit from that arm, and why"))
    legend(out, marks)
    return out


def _nearest(objects: Sequence[tuple[str, str, tuple[float, float]]], xy: tuple[float, float], near_m: float) -> str:
    """``": bb1 (big bolt)"`` for the object nearest ``xy`` (workplane, m) within ``near_m``, else ``""``."""
    found = min(objects, key=lambda o: math.dist(o[2], xy), default=None)
    if found is None or math.dist(found[2], xy) > near_m:
        return ""
    return f": {found[0]} ({found[1].replace('_', ' ')})"


def draw_calibration(
    image: Image,
    markers: Mapping[int, NDArray[np.float64]],
    corner_ids: Sequence[int],
    workplane: Workplane | None,
    intrinsics: CameraIntrinsics,
    corner_pixels: Sequence[tuple[float, float]] = (),
) -> Image:
    """A copy of ``image`` with what a calibration used: each ArUco marker found (outlined,
    its id; the board's corner markers in green, others grey), the four corners by name (at
    ``corner_pixels`` when given: clicked ones), the board's outline and its planarity."""
    out = np.asarray(image.copy() if image.ndim == 3 else cv2.cvtColor(image, cv2.COLOR_GRAY2BGR), dtype=np.uint8)
    for marker_id, corners in markers.items():
        colour = BOARD if marker_id in corner_ids else OTHER
        cv2.polylines(out, [np.round(corners).astype(np.int32)], True, colour, 2, cv2.LINE_AA)
        top = corners[np.argmin(corners[:, 1])]
        label(out, f"id {marker_id}", (round(top[0]) - 20, round(top[1]) - 26), colour, 0.45)
    marks = [Mark("box", BOARD, "a corner marker found (id)")] if markers else []
    if any(i not in corner_ids for i in markers):
        marks.append(Mark("box", OTHER, "another marker (a tagged object)"))
    if workplane is not None:
        draw_board(out, workplane, intrinsics, OPERATOR)
        pixels = [px(intrinsics, c) for c in workplane.corners_camera]
        marks.append(Mark("line", OPERATOR, "board outline (the workplane's corners)"))
    else:
        pixels = []
    if corner_pixels:
        pixels = [(round(u), round(v)) for u, v in corner_pixels]
    for name, p in zip(CORNER_NAMES, pixels, strict=False):
        if p is not None:
            cv2.drawMarker(out, p, OPERATOR, cv2.MARKER_TILTED_CROSS, 18, 2, cv2.LINE_AA)
            label(out, name.replace("_", "-"), (p[0] + 10, p[1] + 8), OPERATOR)
    if pixels:
        marks.append(Mark("x", OPERATOR, "corner, by name" + (" (the pixels given)" if corner_pixels else "")))
    if workplane is not None:
        w, h = workplane.size_m
        marks.append(Mark("text", WHITE, f"board {w * 100:.1f} x {h * 100:.1f} cm; planarity residual "
                                         f"{workplane.rms_residual_m * 1000:.1f} mm rms, "
                                         f"{workplane.max_residual_m * 1000:.1f} mm max"))  # fmt: skip
    legend(out, marks)
    return out


@dataclass(frozen=True)
class Choice:
    """One selection of a session: what the operator meant and what the cell chose (board x,
    y in metres each; None where there was none), with a short name for the picture."""

    name: str
    meant: tuple[float, float] | None
    selected: tuple[float, float] | None
    wrong: bool


def draw_outcome(
    image: Image,
    workplane_to_pixel: ToPixel,
    areas: Mapping[str, tuple[tuple[float, float], tuple[float, float]]],
    moves: Sequence[tuple[str, tuple[float, float], tuple[float, float] | None]],
    choices: Sequence[Choice],
    operator_right: tuple[tuple[float, float], tuple[float, float]],
    hand: Sequence[tuple[float, float]] = (),
) -> Image:
    """The board after a session. ``workplane_to_pixel``: a function of a board (x, y) to its
    pixel; ``areas``: id -> (centre, size); ``moves``: (object label, start, end or None when
    it left the board); ``choices``: each selection; ``operator_right``: two board points, from
    the operator's left towards their right, for the arrow that says which side that is;
    ``hand``: the robot's hand's path, board (x, y) seen from above."""
    to_px = workplane_to_pixel
    area_colour, moved, meant_colour, selected_colour, wrong_colour = (255, 170, 70), (0, 140, 255), (
        255, 0, 255), OPERATOR, (0, 0, 255)  # fmt: skip
    marks = [Mark("line", BOARD, "the board (calibrated corners)"), Mark("box", area_colour, "place area"),
             Mark("cross", WHITE, "where an object lay at the start"),
             Mark("arrow", moved, "moved by the robot"), Mark("ring", meant_colour, "what the operator meant"),
             Mark("diamond", selected_colour, "what the cell selected (in the ring: the one meant)")]  # fmt: skip
    if any(c.wrong for c in choices):
        marks.append(Mark("diamond", wrong_colour, "a WRONG selection (not the one meant)"))
    if len(hand) > 1:
        marks.append(Mark("line", HAND, "where the robot's hand went (seen from above)"))
    band = legend_height(marks, 0.45) + 16  # the legend goes below the board, covering nothing
    out = np.concatenate([image, np.full((band, image.shape[1], 3), 40, np.uint8)], axis=0)
    for area_id, ((cx, cy), (w, h)) in areas.items():
        corners = [to_px((cx + sx * w / 2, cy + sy * h / 2)) for sx, sy in ((-1, -1), (-1, 1), (1, 1), (1, -1))]
        cv2.polylines(out, [np.array(corners, dtype=np.int32)], True, area_colour, 2, cv2.LINE_AA)
        top = min(corners, key=lambda p: (p[1], p[0]))
        label(out, area_id, (top[0] + 4, top[1] + 4), WHITE, 0.45)
    if len(hand) > 1:  # under everything else: the other marks stay readable over it
        path = np.array([to_px(p) for p in hand], dtype=np.int32)
        cv2.polylines(out, [path], False, HAND, 1, cv2.LINE_AA)
    for _, start, end in moves:
        a = to_px(start)
        if end is not None and end != start:
            b = to_px(end)
            cv2.arrowedLine(out, a, b, moved, 2, cv2.LINE_AA, tipLength=_tip(a, b))
    for name, start, _ in moves:
        a = to_px(start)
        _cross(out, a, WHITE)
        label(out, name, (a[0] + 8, a[1] + 6), WHITE, 0.4)
    for c in choices:
        if c.meant is not None:
            cv2.circle(out, to_px(c.meant), 11, meant_colour, 2, cv2.LINE_AA)
        if c.selected is not None:
            s = to_px(c.selected)
            cv2.drawMarker(out, s, wrong_colour if c.wrong else selected_colour, cv2.MARKER_DIAMOND, 16, 2,
                           cv2.LINE_AA)  # fmt: skip
    a, b = to_px(operator_right[0]), to_px(operator_right[1])
    cv2.arrowedLine(out, a, b, WHITE, 2, cv2.LINE_AA, tipLength=_tip(a, b))
    label(out, "the operator's right (they face the camera)", (b[0] - 200, b[1] - 30), WHITE, 0.45)
    legend(out, marks, corner="bottom-left", scale=0.45)
    return out


def draw_operator_calibration(board_size_m: tuple[float, float], gestures: Mapping[str, tuple[
        Sequence[XY], Sequence[Sequence[XY]]]], corrected: Mapping[str, Callable[[XY], XY]],
        px_per_m: float = 1200.0) -> Image:  # fmt: skip
    """The board from above (x to the right, y up, as the camera sees it), the targets
    (crosses), and per arm each careful gesture's mean before the correction (a ring, joined
    to its target) and after it (a dot). ``gestures``: arm -> (targets, means per target);
    ``corrected``: arm -> a function of an (x, y) to its corrected (x, y)."""
    w, h = board_size_m
    margin = 40
    marks = [
        Mark("cross", WHITE, "a printed target"),
        Mark("line", BOARD, "the board from above (camera below, operator above)"),
    ]
    for arm in gestures:  # each arm's marks in its colour, the legend too
        marks.append(Mark("ring", ARM_COLOURS.get(arm, OTHER), f"{arm} arm: a careful gesture, as pointed"))
        if arm in corrected:
            marks.append(
                Mark("dot", ARM_COLOURS.get(arm, OTHER), f"{arm} arm: that gesture after the fitted correction")
            )
    top = legend_height(marks) + 16
    width, height = round(w * px_per_m) + 2 * margin, round(h * px_per_m) + 2 * margin + top
    out = np.full((height, width, 3), 235, np.uint8)

    def to_px(xy: tuple[float, float]) -> tuple[int, int]:
        return round(margin + xy[0] * px_per_m), round(top + margin + (h - xy[1]) * px_per_m)

    cv2.rectangle(out, to_px((0.0, h)), to_px((w, 0.0)), BOARD, 2, cv2.LINE_AA)
    out[:top] = 40
    for arm, (targets, means) in gestures.items():
        colour = ARM_COLOURS.get(arm, OTHER)
        fix = corrected.get(arm)
        for target, held in zip(targets, means, strict=True):
            t = to_px(target)
            for m in held:
                cv2.line(out, t, to_px(m), colour, 1, cv2.LINE_AA)
                cv2.circle(out, to_px(m), 6, colour, 2, cv2.LINE_AA)
                if fix is not None:
                    cv2.circle(out, to_px(fix(m)), 5, colour, -1, cv2.LINE_AA)
    for target in {t for targets, _ in gestures.values() for t in targets}:
        _cross(out, to_px(target), WHITE, 17)
    legend(out, marks)
    return out


def _cross(image: Image, at: tuple[int, int], colour: Colour, size: int = 13) -> None:
    """A cross in ``colour`` with a dark outline: it reads on a light board and a dark legend."""
    cv2.drawMarker(image, at, (20, 20, 20), cv2.MARKER_CROSS, size + 2, 4, cv2.LINE_AA)
    cv2.drawMarker(image, at, colour, cv2.MARKER_CROSS, size, 2, cv2.LINE_AA)


def _tip(a: tuple[int, int], b: tuple[int, int], length_px: float = 14.0) -> float:
    """An arrowhead of about ``length_px`` whatever the arrow's length (OpenCV's is a fraction)."""
    return float(min(0.5, length_px / max(np.hypot(b[0] - a[0], b[1] - a[1]), 1.0)))


def _pose_pixel(pose: Pose2D | None, name: str) -> tuple[int, int] | None:
    if pose is None or (i := pose.layout.index(name)) is None:
        return None
    u, v, c = pose.keypoints[i]
    if c < MIN_CONFIDENCE or not (np.isfinite(u) and np.isfinite(v)) or u < 0:
        return None
    return round(float(u)), round(float(v))


def draw_pointing(image: Image, cell: CellConfig, workplane: Workplane, intrinsics: CameraIntrinsics,
                  depth: DepthImage, poses: Sequence[Pose2D]) -> tuple[PerceptionFrame, Image]:  # fmt: skip
    """One frame's 2-D ``poses`` and ``depth`` through ``cell``'s perception (on a calibrated
    ``workplane``, for a camera with ``intrinsics``), and ``image`` with what it saw drawn
    (:func:`draw_projection`): ``point --annotate``'s picture. The perception frame and the picture."""
    front = assemble_front(cell, lambda: 0.0, EventLog(lambda: 0.0), workplane=workplane, intrinsics=intrinsics)
    assert front.perception is not None
    frame = front.perception.poses(0.0, poses, depth)
    points = [p for person in frame.people for p in person.points.values()]
    objects = [(o.id, o.class_id, o.at) for o in cell.objects]  # the cell file's: where they lie
    return frame, draw_projection(image, workplane, intrinsics, frame.people, points, operator=frame.operator,
                                  objects=objects, near_m=cell.snap.radius_m)  # fmt: skip
