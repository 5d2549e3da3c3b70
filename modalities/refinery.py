"""The gesturing refinery: keypoints + depth -> 3-D joints -> ray -> plane hit -> GesturePoint.

Per person and per arm, every frame:

1. the ray's two joints (shoulder->wrist by default) are looked up in the pose's layout;
   a joint that is absent, (-1, -1), below the confidence threshold or outside the image is
   missing (the reference used (-1, -1) keypoints: its check was always true);
2. each joint's depth is the median of the valid depths in a small window (the reference
   read one pixel, so holes and edges gave wild points), then the joint is deprojected;
3. the ray meets the workplane's plane; parallel rays, rays pointing away from the plane and
   too-short rays are dropped;
4. the hit is kept only inside the board's polygon (the reference used the axis-aligned box
   of the corners in the camera frame);
5. with ``activation``, only an arm that points is a sample (:meth:`GesturingRefinery._activity`):
   raised towards the board (not hanging), extended, with plausible bones (an upper arm and
   forearm of human proportions: a wrist estimated on top of the other arm makes a forearm
   far too long, the paper's ghost gestures of overlapping arms), its wrist still (not in
   transit, not coming down) and not on the other arm's wrist (then the less extended arm is
   the ghost);
6. hits go into that person's and arm's own buffer (the reference mixed people), which is
   cleared after a gap longer than ``stale_after_s`` (the reference kept a stale mean alive
   through up to 10 misses); with ``min_samples`` hits buffered the running mean is a
   :class:`GesturePoint`.

Every dropped sample is counted by :class:`DropReason`; nothing raises on bad data.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from modalities.geometry.depth import DepthImage, robust_depths_at
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.geometry.plane import RayOutcome, intersect_ray_xyz
from modalities.geometry.polygon import dilated, point_in_polygon
from modalities.geometry.transform import RigidTransform
from modalities.keypoints import KeypointLayout, Pose2D
from modalities.schema import Section
from modalities.settings import Choice, Flag, Integer, Keys, Number, Numbers
from modalities.workplane import Workplane

FloatArray = NDArray[np.float64]
ARMS = ("right", "left")


class RayKind(Enum):
    """Which joints define the pointing ray (origin -> through)."""

    SHOULDER_WRIST = "shoulder_wrist"
    ELBOW_WRIST = "elbow_wrist"
    EYE_WRIST = "eye_wrist"

    def joints(self, arm: str) -> tuple[str, str]:
        origin = {"shoulder_wrist": "shoulder", "elbow_wrist": "elbow", "eye_wrist": "eye"}
        return f"{arm}_{origin[self.value]}", f"{arm}_wrist"


class DropReason(Enum):
    """Why one arm's sample in one frame gave no hit."""

    MISSING_KEYPOINT = "missing_keypoint"
    NO_DEPTH = "no_depth"
    DEGENERATE_RAY = "degenerate_ray"
    PARALLEL_RAY = "parallel_ray"
    POINTING_AWAY = "pointing_away"
    OUTSIDE_WORKPLANE = "outside_workplane"
    INACTIVE = "arm_inactive"  # resting, lowered, bent or moving: not pointing (activation)
    GHOST = "ghost_arm"  # implausible bones or on the other arm's wrist (activation)


# Activation (``gesture.activation``): what makes an arm's sample a pointing one.
RAISED_MIN = 0.3  # the shoulder->wrist direction's share along the board (a hanging arm: < 0.1)
EXTENDED_MIN = 0.85  # |shoulder->wrist| over upper arm + forearm (a straight arm: 1)
FOREARM_RATIO = (0.55, 1.6)  # forearm over upper arm (people: about 0.8-1.1)
STILL_MAX_M_S = 0.6  # the wrist's speed between two frames (a transit: 1 m/s and more)
STILL_GAP_S = 0.2  # frames further apart than this do not measure a speed
SAME_WRIST_M = 0.06  # both wrists this close: one of the arms is a ghost


GESTURE = Keys(
    "gesture", "The gesturing refinery: from keypoints and depth to a pointed spot per arm.",
    Choice("ray", "shoulder_wrist", "the joints of the pointing ray", choices=tuple(r.value for r in RayKind)),
    Integer("buffer", 5, "hits averaged into a gesture point", min=1, max=1000),
    Integer("min_samples", 5, "hits before a gesture point is given (at most `buffer`)", min=1,
            shown="`buffer`"),
    Number("stale_after", 0.5, "a longer gap without hits clears the buffer", "s", min=0.0, max=10.0,
           exclusive_min=True),
    Number("min_confidence", 0.3, "keypoints less sure than this are missing", min=0.0, max=1.0),
    Integer("depth_window", 5, "side of the square window of the robust depth (odd)", "px", min=1, max=99),
    Numbers("depth_range", (0.2, 6.0), "valid depths, [min, max] within 20 m", "m", n=2, min=0.0),
    Number("min_ray_length", 0.08, "origin and through joints closer than this make no ray", "m", min=0.0,
           max=0.5),
    Number("track_gate", 120.0, "a pose without a track id joins the nearest track within this", "px", min=0.0,
           max=10000.0, exclusive_min=True),
    Flag("activation", True, "only an arm that points gives samples (raised, extended, of plausible bones, its "
         "wrist still and not on the other arm's); `false`: every ray that meets the board, the paper's"),
)  # fmt: skip


@dataclass(frozen=True)
class RefineryParams:
    """Settings of the refinery (``gesture:`` in the cell configuration).

    Attributes:
        ray: the joints of the pointing ray.
        buffer_size: hits averaged into a GesturePoint (the paper: 5).
        min_samples: hits needed before a GesturePoint is given (at most ``buffer_size``).
        stale_after_s: a gap without hits longer than this clears the buffer.
        min_confidence: keypoints below this confidence are missing.
        depth_window_px: side of the square window of the robust depth (odd).
        depth_min_m, depth_max_m: valid depth range.
        min_ray_length_m: origin and through joints closer than this make no ray.
        track_gate_px: a pose without a track id joins the nearest track within this distance.
        activation: only an arm that points gives samples (raised, extended, plausible and
            still; step 5 above); off: every arm whose ray meets the board does (the paper's).
    """

    ray: RayKind = RayKind.SHOULDER_WRIST  # GESTURE's `ray` default, as the enum (a test checks they agree)
    buffer_size: int = GESTURE.default("buffer")
    min_samples: int = GESTURE.default("min_samples")
    stale_after_s: float = GESTURE.default("stale_after")
    min_confidence: float = GESTURE.default("min_confidence")
    depth_window_px: int = GESTURE.default("depth_window")
    depth_min_m: float = GESTURE.default("depth_range")[0]
    depth_max_m: float = GESTURE.default("depth_range")[1]
    min_ray_length_m: float = GESTURE.default("min_ray_length")
    track_gate_px: float = GESTURE.default("track_gate")
    activation: bool = GESTURE.default("activation")

    def __post_init__(self) -> None:
        if self.buffer_size < 1:
            raise ValueError(f"buffer_size must be at least 1, got {self.buffer_size}")
        if not 1 <= self.min_samples <= self.buffer_size:
            raise ValueError(f"min_samples must be in [1, buffer_size], got {self.min_samples}")
        if self.depth_window_px < 1 or self.depth_window_px % 2 == 0:
            raise ValueError(f"depth_window_px must be odd and positive, got {self.depth_window_px}")
        if not 0 < self.depth_min_m < self.depth_max_m:
            raise ValueError(f"depth range must be 0 < min < max, got {self.depth_min_m}, {self.depth_max_m}")

    @staticmethod
    def from_section(s: Section) -> RefineryParams:
        s.known(*GESTURE.names())
        ray = GESTURE.read(s, "ray")
        buffer_size = GESTURE.read(s, "buffer")
        depth_range = GESTURE.read(s, "depth_range")
        if depth_range[1] > 20.0:  # what RGB-D cameras measure
            raise s.error("depth_range", "[min, max] within 20 m", list(depth_range))
        depth_window = GESTURE.read(s, "depth_window")
        if depth_window % 2 == 0:
            raise s.error("depth_window", "an odd number of pixels", depth_window)
        if depth_range[0] >= depth_range[1]:
            raise s.error("depth_range", "[min, max] with min < max", list(depth_range))
        return RefineryParams(
            ray=RayKind(ray),
            buffer_size=buffer_size,
            min_samples=GESTURE.read(s, "min_samples", buffer_size, max=buffer_size),
            stale_after_s=GESTURE.read(s, "stale_after"),
            min_confidence=GESTURE.read(s, "min_confidence"),
            depth_window_px=depth_window,
            depth_min_m=depth_range[0],
            depth_max_m=depth_range[1],
            min_ray_length_m=GESTURE.read(s, "min_ray_length"),  # shoulder to wrist is < 0.7 m
            track_gate_px=GESTURE.read(s, "track_gate"),
            activation=GESTURE.read(s, "activation"),
        )


class GesturePoint(NamedTuple):
    """The buffered pointed spot of one arm of one person.

    Attributes:
        p_workplane: mean hit (x, y, z) in the workplane frame (z = 0 on the board), metres.
        p_camera: the same point in the camera frame.
        p_base: in the robot base frame, when the cell gives the base's pose, else None.
        stamp: time of the newest hit, seconds.
        hits_workplane: the buffered hits averaged (workplane frame), oldest first.
    """

    person_id: int
    arm: str
    stamp: float
    p_workplane: tuple[float, float, float]
    p_camera: tuple[float, float, float]
    p_base: tuple[float, float, float] | None
    hits_workplane: tuple[tuple[float, float, float], ...]

    @property
    def xy(self) -> tuple[float, float]:
        return self.p_workplane[0], self.p_workplane[1]

    @property
    def samples(self) -> int:
        return len(self.hits_workplane)

    @property
    def spread_m(self) -> float:
        """Largest distance of a buffered hit from their mean."""
        return max(math.dist(h[:3], self.p_workplane) for h in self.hits_workplane)


Vec3 = tuple[float, float, float]
_NAN3: Vec3 = (math.nan, math.nan, math.nan)


class ArmSample(NamedTuple):
    """One arm in one frame: the joints, and the hit or why there is none.

    ``origin_camera`` and ``through_camera`` are the ray's joints in the camera frame (NaN
    where unknown); ``hit_workplane``/``hit_camera`` are set exactly when ``dropped`` is None.
    """

    arm: str
    origin_camera: Vec3
    through_camera: Vec3
    hit_workplane: Vec3 | None
    hit_camera: Vec3 | None
    dropped: DropReason | None


class PersonFrame(NamedTuple):
    """One person in one frame: each arm's sample and its GesturePoint when one is ready.

    ``xy_workplane``: where the person stands, the mean of their rays' origins (the
    shoulders, by default) in the workplane's x, y, metres; None when no origin was seen.
    ``pose``: the 2-D pose this was refined from (its keypoints, for pictures of the frame).
    """

    person_id: int
    arms: dict[str, ArmSample]
    points: dict[str, GesturePoint]
    xy_workplane: tuple[float, float] | None = None
    pose: Pose2D | None = None


class _ArmBuffer:
    """The last hits (workplane frame) of one arm, with the newest stamp."""

    def __init__(self, size: int) -> None:
        self.rows: deque[Vec3] = deque(maxlen=size)
        self.last_stamp = -math.inf

    def add(self, stamp: float, row: Vec3, stale_after_s: float) -> None:
        if stamp - self.last_stamp > stale_after_s:
            self.rows.clear()
        self.rows.append(row)
        self.last_stamp = stamp

    def mean(self) -> Vec3:
        n = len(self.rows)
        xs, ys, zs = zip(*self.rows, strict=True)
        return sum(xs) / n, sum(ys) / n, sum(zs) / n


class GesturingRefinery:
    """Turns frames of 2-D poses and aligned depth into buffered GesturePoints per arm.

    The per-frame path is plain Python over the few joints of a frame (NumPy's per-call cost
    would dominate at this size); it computes exactly what the vectorised geometry functions
    compute, which the tests check.

    Args:
        workplane: the calibrated workplane (camera frame).
        intrinsics: the colour stream's intrinsics (depth aligned to it).
        params: refinery settings.
        base_from_workplane: the workplane in the robot base frame, for ``p_base``.
        outline_margin_m: hits this far outside the board still count (an operator's
            calibration may bring them back onto it; the caller then drops the points that
            stay outside, see :meth:`on_board`).
    """

    def __init__(
        self,
        workplane: Workplane,
        intrinsics: CameraIntrinsics,
        params: RefineryParams | None = None,
        base_from_workplane: RigidTransform | None = None,
        outline_margin_m: float = 0.0,
    ) -> None:
        self.workplane = workplane
        self.intrinsics = intrinsics
        self.params = params or RefineryParams()
        self.base_from_workplane = base_from_workplane
        t = workplane.camera_from_workplane
        self._origin: Vec3 = _vec3(t.translation)
        self._axes = [_vec3(t.rotation[:, i]) for i in range(3)]  # workplane axes in camera
        self._normal = _vec3(workplane.plane_camera.normal)
        self._offset = workplane.plane_camera.offset
        self._camera = _rows(t)
        self._base = None if base_from_workplane is None else _rows(base_from_workplane)
        self.board_outline = [(float(x), float(y)) for x, y in workplane.outline_workplane]
        self._outline = dilated(self.board_outline, outline_margin_m)
        self._joint_index: dict[str, tuple[NDArray[np.intp], tuple[int | None, ...]]] = {}
        self._buffers: dict[tuple[int, str], _ArmBuffer] = {}
        self._tracks: dict[int, tuple[float, float, float]] = {}  # id -> (stamp, u, v)
        self._wrists: dict[tuple[int, str], tuple[float, Vec3]] = {}  # (id, arm) -> (stamp, wrist): speed
        self._next_track = 0
        self.drops: Counter[DropReason] = Counter()
        self.hits = 0

    def reset(self) -> None:
        """Forget all buffers, tracks and counts."""
        self._buffers.clear()
        self._tracks.clear()
        self._wrists.clear()
        self.drops.clear()
        self.hits = 0

    def latest(self, arm: str, stamp: float, person_id: int | None = None) -> GesturePoint | None:
        """The freshest ready GesturePoint of ``arm`` at time ``stamp`` (None when stale)."""
        best: tuple[int, _ArmBuffer] | None = None
        p = self.params
        for (pid, a), buf in self._buffers.items():
            if a != arm or (person_id is not None and pid != person_id):
                continue
            ready = stamp - buf.last_stamp <= p.stale_after_s and len(buf.rows) >= p.min_samples
            if ready and (best is None or buf.last_stamp > best[1].last_stamp):
                best = (pid, buf)
        return None if best is None else self._point(best[0], arm, best[1])

    # -- the per-frame path -----------------------------------------------------------------
    def process(self, stamp: float, poses: Sequence[Pose2D], depth: DepthImage) -> list[PersonFrame]:
        """Refine one frame. Bad keypoints or depth never raise: those samples are dropped.

        Raises:
            ValueError: the depth image's size is not the intrinsics' (a wiring error).
        """
        k = self.intrinsics
        if depth.shape != (k.height, k.width):
            raise ValueError(f"depth image is {depth.shape[1]}x{depth.shape[0]}, intrinsics {k.width}x{k.height}")
        frames = []
        for pose in poses:
            joints, pixels = self._joints(pose, depth)
            pid = self._track(pose, stamp, pixels)
            arms: dict[str, ArmSample] = {}
            points: dict[str, GesturePoint] = {}
            inactive = self._activity(pid, stamp, joints[4:]) if self.params.activation else {}
            for a, arm in enumerate(ARMS):
                origin, through = joints[2 * a], joints[2 * a + 1]
                sample = self._arm(arm, origin, through)
                if sample.dropped is None and arm in inactive:
                    sample = sample._replace(hit_workplane=None, hit_camera=None, dropped=inactive[arm])
                arms[arm] = sample
                if sample.dropped is not None:
                    self.drops[sample.dropped] += 1
                    continue
                self.hits += 1
                buf = self._buffers.get((pid, arm))
                if buf is None:
                    buf = self._buffers[(pid, arm)] = _ArmBuffer(self.params.buffer_size)
                assert sample.hit_workplane is not None
                buf.add(stamp, sample.hit_workplane, self.params.stale_after_s)
                if len(buf.rows) >= self.params.min_samples:
                    points[arm] = self._point(pid, arm, buf)
            frames.append(PersonFrame(pid, arms, points, self._standing(joints[0], joints[2]), pose))
        return frames

    def _standing(self, *origins: Vec3 | DropReason) -> tuple[float, float] | None:
        """The mean of the seen ray origins (camera frame) in the workplane's x, y."""
        seen = [o for o in origins if type(o) is tuple]
        if not seen:
            return None
        n = len(seen)
        cx, cy, cz = (sum(o[i] for o in seen) / n for i in range(3))
        (ox, oy, oz), (ax, ay, _) = self._origin, self._axes
        dx, dy, dz = cx - ox, cy - oy, cz - oz
        return ax[0] * dx + ax[1] * dy + ax[2] * dz, ay[0] * dx + ay[1] * dy + ay[2] * dz

    def _joints(self, pose: Pose2D, depth: DepthImage) -> tuple[list[Vec3 | DropReason], list[tuple[float, float]]]:
        """The ray joints (right origin, right through, left origin, left through), then the
        arms' joints, in the camera frame, or why each is unknown; and the pixels of the
        distinct joints that are present (each joint's depth is read once, however many
        roles it has: a shoulder is a ray's origin and an arm's shoulder)."""
        p, k = self.params, self.intrinsics
        rows, slots = self._indices(pose.layout)
        umax, vmax, min_conf = k.width - 0.5, k.height - 0.5, p.min_confidence
        present: list[int] = []
        pixels: list[tuple[float, float]] = []
        for r, (u, v, c) in enumerate(pose.keypoints[rows].tolist()):
            if c >= min_conf and 0 <= u <= umax and 0 <= v <= vmax:
                present.append(r)
                pixels.append((u, v))
        seen: list[Vec3 | DropReason] = [DropReason.MISSING_KEYPOINT] * len(rows)
        depths = robust_depths_at(depth, pixels, p.depth_window_px, p.depth_min_m, p.depth_max_m)
        if k.distorted:
            uv = np.array(pixels, dtype=np.float64).reshape(-1, 2)
            xs, ys = (a.tolist() for a in k.normalised(uv))
        else:
            xs = [(u - k.ppx) / k.fx for u, _ in pixels]
            ys = [(v - k.ppy) / k.fy for _, v in pixels]
        for r, x, y, z in zip(present, xs, ys, depths, strict=True):
            seen[r] = (x * z, y * z, z) if z == z else DropReason.NO_DEPTH
        return [DropReason.MISSING_KEYPOINT if s is None else seen[s] for s in slots], pixels

    def _arm(self, arm: str, origin: Vec3 | DropReason, through: Vec3 | DropReason) -> ArmSample:
        if type(origin) is DropReason or type(through) is DropReason:
            missing = DropReason.MISSING_KEYPOINT
            reason = missing if missing in (origin, through) else DropReason.NO_DEPTH
            o = origin if type(origin) is tuple else _NAN3
            w = through if type(through) is tuple else _NAN3
            return ArmSample(arm, o, w, None, None, reason)
        assert type(origin) is tuple and type(through) is tuple
        outcome, hx, hy, hz = intersect_ray_xyz(self._normal, self._offset, origin, through)
        if outcome is not RayOutcome.HIT:
            return ArmSample(arm, origin, through, None, None, _OUTCOME_REASON[outcome])
        if math.dist(origin, through) < self.params.min_ray_length_m:
            return ArmSample(arm, origin, through, None, None, DropReason.DEGENERATE_RAY)
        (ox, oy, oz), (ax, ay, az) = self._origin, self._axes
        dx, dy, dz = hx - ox, hy - oy, hz - oz
        wx = ax[0] * dx + ax[1] * dy + ax[2] * dz
        wy = ay[0] * dx + ay[1] * dy + ay[2] * dz
        wz = az[0] * dx + az[1] * dy + az[2] * dz
        if not point_in_polygon(wx, wy, self._outline):
            return ArmSample(arm, origin, through, None, None, DropReason.OUTSIDE_WORKPLANE)
        return ArmSample(arm, origin, through, (wx, wy, wz), (hx, hy, hz), None)

    def on_board(self, point: GesturePoint) -> bool:
        """Whether a gesture point lies on the board itself (not only within the margin)."""
        return point_in_polygon(point.p_workplane[0], point.p_workplane[1], self.board_outline)

    def moved(self, point: GesturePoint, xy: tuple[float, float]) -> GesturePoint:
        """``point`` moved to ``xy`` on the board (workplane frame; a calibration's
        correction), its hits shifted with it and its other frames recomputed."""
        dx, dy = xy[0] - point.p_workplane[0], xy[1] - point.p_workplane[1]
        p: Vec3 = (xy[0], xy[1], point.p_workplane[2])
        hits = tuple((h[0] + dx, h[1] + dy, h[2]) for h in point.hits_workplane)
        p_base = None if self._base is None else _affine(self._base, p)
        return point._replace(p_workplane=p, p_camera=_affine(self._camera, p), p_base=p_base, hits_workplane=hits)

    def _point(self, person_id: int, arm: str, buf: _ArmBuffer) -> GesturePoint:
        p = buf.mean()  # the mean commutes with rigid transforms: transform it, not each hit
        p_base = None if self._base is None else _affine(self._base, p)
        return GesturePoint(person_id, arm, buf.last_stamp, p, _affine(self._camera, p), p_base, tuple(buf.rows))

    def _activity(self, pid: int, stamp: float, limbs: Sequence[Vec3 | DropReason]) -> dict[str, DropReason]:
        """The arms that do not point this frame, and why (``limbs``: shoulder, elbow, wrist
        of the right arm, then of the left, camera frame). An arm whose joints are unknown is
        not judged here (its ray decides)."""
        out: dict[str, DropReason] = {}
        extension: dict[str, float] = {}
        wrists: dict[str, Vec3] = {}
        nx, ny, nz = self._normal
        for a, arm in enumerate(ARMS):
            s, e, w = limbs[3 * a : 3 * a + 3]
            if type(w) is tuple:
                wrists[arm] = w
                last = self._wrists.get((pid, arm))
                self._wrists[(pid, arm)] = (stamp, w)
                dt = stamp - last[0] if last is not None else math.inf
                if last is not None and 0 < dt <= STILL_GAP_S and math.dist(w, last[1]) / dt > STILL_MAX_M_S:
                    out[arm] = DropReason.INACTIVE  # in transit, or coming down
            if type(s) is not tuple or type(w) is not tuple:
                continue
            reach = math.dist(s, w)
            if reach <= 1e-9:
                continue
            along_normal = abs((w[0] - s[0]) * nx + (w[1] - s[1]) * ny + (w[2] - s[2]) * nz) / reach
            if math.sqrt(max(0.0, 1 - along_normal**2)) < RAISED_MIN:
                out.setdefault(arm, DropReason.INACTIVE)  # hanging, or lowered
            if type(e) is tuple:
                upper, fore = math.dist(s, e), math.dist(e, w)
                if upper <= 1e-9 or not FOREARM_RATIO[0] <= fore / upper <= FOREARM_RATIO[1]:
                    out[arm] = DropReason.GHOST
                    continue
                extension[arm] = reach / (upper + fore)
                if extension[arm] < EXTENDED_MIN:
                    out.setdefault(arm, DropReason.INACTIVE)  # bent
        if len(wrists) == 2 and math.dist(wrists["right"], wrists["left"]) < SAME_WRIST_M:
            # one wrist seen on top of the other: the less extended arm is the ghost
            ghost = min(ARMS, key=lambda arm: extension.get(arm, 0.0))
            out[ghost] = DropReason.GHOST
        return out

    def _indices(self, layout: KeypointLayout) -> tuple[NDArray[np.intp], tuple[int | None, ...]]:
        """The layout's rows of the distinct joints the refinery reads, and per joint of
        (right origin, right through, left origin, left through), then with activation the
        arms' joints (right shoulder, elbow, wrist, left ...), its place among those rows
        (None: the layout lacks it)."""
        cached = self._joint_index.get(layout.name)
        if cached is None:
            names = [j for arm in ARMS for j in self.params.ray.joints(arm)]
            if self.params.activation:
                names += [f"{arm}_{j}" for arm in ARMS for j in ("shoulder", "elbow", "wrist")]
            found = [layout.index(j) for j in names]
            rows = list(dict.fromkeys(f for f in found if f is not None))
            slots = tuple(None if f is None else rows.index(f) for f in found)
            cached = self._joint_index[layout.name] = (np.array(rows, dtype=np.intp), slots)
        return cached

    def _track(self, pose: Pose2D, stamp: float, pixels: list[tuple[float, float]]) -> int:
        """A stable id per person: the pose source's, else the nearest recent track."""
        if pose.person_id is not None:
            return pose.person_id
        stale = self.params.stale_after_s
        for t in [t for t, (s, _, _) in self._tracks.items() if stamp - s > stale]:
            del self._tracks[t]  # the person left: forget them and their buffers
            for arm in ARMS:
                self._buffers.pop((t, arm), None)
                self._wrists.pop((t, arm), None)
        best = None
        if pixels:
            cu = sum(u for u, _ in pixels) / len(pixels)
            cv = sum(v for _, v in pixels) / len(pixels)
            best_d = self.params.track_gate_px
            for t, (s, u, v) in self._tracks.items():
                d = math.hypot(cu - u, cv - v)
                if s < stamp and d <= best_d:  # s < stamp: one track per person per frame
                    best, best_d = t, d
        if best is None:
            best = self._next_track
            self._next_track += 1
        if pixels:
            self._tracks[best] = (stamp, cu, cv)
        return best


_Affine = tuple[tuple[Vec3, Vec3, Vec3], Vec3]


def _rows(t: RigidTransform) -> _Affine:
    r = t.rotation
    return (_vec3(r[0]), _vec3(r[1]), _vec3(r[2])), _vec3(t.translation)


def _affine(t: _Affine, p: Vec3) -> Vec3:
    """``R @ p + t`` in plain Python."""
    (r0, r1, r2), (tx, ty, tz) = t
    x, y, z = p
    return (
        r0[0] * x + r0[1] * y + r0[2] * z + tx,
        r1[0] * x + r1[1] * y + r1[2] * z + ty,
        r2[0] * x + r2[1] * y + r2[2] * z + tz,
    )


def _vec3(a: ArrayLike) -> Vec3:
    x, y, z = (float(v) for v in np.asarray(a, dtype=np.float64).reshape(3))
    return x, y, z


_OUTCOME_REASON = {
    RayOutcome.NOT_FINITE: DropReason.NO_DEPTH,
    RayOutcome.DEGENERATE: DropReason.DEGENERATE_RAY,
    RayOutcome.PARALLEL: DropReason.PARALLEL_RAY,
    RayOutcome.POINTING_AWAY: DropReason.POINTING_AWAY,
}
