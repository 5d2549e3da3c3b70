"""A simulated RGB-D camera over the board: depth of the table and the operator's body,
colour images of the ArUco calibration board, and 2-D keypoints of 3-D joints.

The table is the infinite plane z = 0 of the workplane frame (the board lies on it); rays
that never meet it return no depth (0), like a RealSense looking at a far wall.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np
from numpy.typing import NDArray

from modalities.cell import Board
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.geometry.transform import RigidTransform
from modalities.keypoints import KeypointLayout, Pose2D

FloatArray = NDArray[np.float64]

# Body segments drawn into the depth image, with their radius in metres.
_LIMBS = (
    ("right_shoulder", "right_elbow", 0.045),
    ("right_elbow", "right_wrist", 0.035),
    ("left_shoulder", "left_elbow", 0.045),
    ("left_elbow", "left_wrist", 0.035),
    ("right_shoulder", "left_shoulder", 0.06),
    ("neck", "nose", 0.07),
)
_TORSO_RADIUS_M = 0.16
_JOINT_PATCH_M = 0.015
TABLE_GREY, BOARD_GREY = 200, 235  # the colour image's table and board
_TABLE_CACHE: dict[tuple[object, bytes, float], NDArray[np.generic]] = {}


Projected = tuple[str, float, float, float, float]  # a joint: name, u, v (px), depth (m), its patch's radius (px)
Patch = tuple[slice, slice, NDArray[np.generic]]  # what a joint's patch covered: its rows, columns, the depth there


class _Front(NamedTuple):
    """A person's joints in front of the camera (:meth:`SimulatedCamera._in_front`): each as
    projected, its place among the names asked, and which of them lie in the image."""

    joints: list[Projected]
    asked: list[int]
    shown: list[int]


class Observation(NamedTuple):
    """One person in one frame of :meth:`SimulatedCamera.observe`: the keypoints, the depth
    patches painted (for :meth:`~SimulatedCamera.restore`), and the joints in front of the
    camera as projected (for :meth:`~SimulatedCamera.hide_occluded`)."""

    pose: Pose2D
    patches: list[Patch]
    joints: list[Projected]


@dataclass
class SimulatedCamera:
    """Renders what a camera at ``camera_from_workplane`` sees.

    Attributes:
        intrinsics: the colour stream (depth is aligned to it); distortion is not rendered.
        camera_from_workplane: the workplane frame in the camera frame.
        depth_scale_m: metres per unit of the 16-bit depth image.
    """

    intrinsics: CameraIntrinsics
    camera_from_workplane: RigidTransform
    depth_scale_m: float = 0.001

    def table_depth_m(self, dtype: type[np.floating] = np.float32) -> NDArray[np.floating]:
        """(H, W) depth in metres of the table plane z = 0 (NaN where a ray misses it), in
        ``dtype`` (float32 by default: the 16-bit image's millimetres need no more; float64
        for exact depth). Computed row by column, without a (H, W, 3) array of rays."""
        k = self.intrinsics
        workplane_from_camera = self.camera_from_workplane.inverse()
        origin_z = workplane_from_camera.translation[2]
        r = workplane_from_camera.rotation[2]  # a ray's z in the workplane: r . ((u - ppx) / fx, (v - ppy) / fy, 1)
        across = (r[0] * (np.arange(k.width, dtype=dtype) - dtype(k.ppx)) / dtype(k.fx)).astype(dtype)
        down = (r[1] * (np.arange(k.height, dtype=dtype) - dtype(k.ppy)) / dtype(k.fy) + r[2]).astype(dtype)
        ray_z = down[:, None] + across[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            np.divide(dtype(-origin_z), ray_z, out=ray_z)
        ray_z[~(ray_z > 0)] = np.nan
        return ray_z

    def table_image(self) -> DepthImage:
        """A fresh copy of the 16-bit depth image of the empty table (rendered once per camera)."""
        key = (self.intrinsics, self.camera_from_workplane.as_matrix().tobytes(), self.depth_scale_m)
        cached = _TABLE_CACHE.get(key)
        if cached is None:
            cached = _TABLE_CACHE.setdefault(key, self.render_depth().data)
        return DepthImage(cached.copy(), self.depth_scale_m)

    def render_depth(
        self,
        joints_workplane: Mapping[str, FloatArray] | None = None,
        *,
        table: FloatArray | None = None,
        noise_m: float = 0.0,
        rng: np.random.Generator | None = None,
        exact: bool = False,
    ) -> DepthImage:
        """The aligned 16-bit depth image of the table and, if given, a body (joint name ->
        (3,) position in the workplane frame), nearer surfaces hiding farther ones.

        Joints are drawn at their own depth (the skeleton, not the skin in front of it), so
        that exact keypoints recover exact joints. ``exact`` gives float64 metres instead
        (no millimetre steps; NaN for no depth).
        """
        dtype = np.float64 if exact else np.float32
        depth: NDArray[np.floating] = self.table_depth_m(dtype) if table is None else table.astype(dtype)
        if exact:
            if joints_workplane:
                self._draw_body(depth, joints_workplane)
            return DepthImage(depth, 1.0)
        if joints_workplane:
            self._draw_body(depth, joints_workplane)
        if noise_m > 0:
            gen = rng if rng is not None else np.random.default_rng(0)
            depth += np.float32(noise_m) * gen.standard_normal(depth.shape, dtype=np.float32)
        depth *= np.float32(1.0 / self.depth_scale_m)
        np.rint(depth, out=depth)
        depth[~(depth > 0)] = 0  # holes (NaN) and anything behind the camera
        np.minimum(depth, 65535, out=depth)
        return DepthImage(depth.astype(np.uint16), self.depth_scale_m)

    def observe(
        self,
        base: DepthImage,
        joints_workplane: Mapping[str, FloatArray],
        layout: KeypointLayout,
        *,
        noise_px: float = 0.0,
        noise_m: float = 0.0,
        rng: np.random.Generator | None = None,
        confidence: float = 0.9,
        person_id: int | None = None,
    ) -> Observation:
        """The fast path of the simulated cell, one frame: the joints' keypoints (as
        :meth:`keypoints`; ``person_id`` the track id a tracking estimator gives), and each
        joint's surface patch painted into ``base`` in place (the refinery reads depth only
        around keypoints), projecting the joints once. Give its ``patches`` to
        :meth:`restore` after use, its ``joints`` to :meth:`hide_occluded`."""
        kp: list[tuple[float, float, float]] = [(-1.0, -1.0, 0.0)] * layout.size
        slots = {n: i for n in joints_workplane if (i := layout.index(n)) is not None}
        names = list(slots)
        if not names:
            return Observation(Pose2D(layout, np.array(kp), person_id), [], [])
        uv, front = self._in_front(joints_workplane, names)
        gen = rng if rng is not None else np.random.default_rng(0)
        seen_uv = (uv + gen.normal(0.0, noise_px, uv.shape) if noise_px > 0 else uv).tolist()
        width, height = self.intrinsics.width, self.intrinsics.height
        for i in front.shown:
            su, sv = seen_uv[front.asked[i]]
            if 0 <= su < width and 0 <= sv < height:
                kp[slots[front.joints[i][0]]] = (su, sv, confidence)
        saved = self._paint(base, front, noise_m, rng)
        return Observation(Pose2D(layout, np.array(kp), person_id), saved, front.joints)

    def paint(
        self,
        base: DepthImage,
        joints_workplane: Mapping[str, FloatArray],
        layout: KeypointLayout,
        *,
        noise_m: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> tuple[list[Patch], list[Projected]]:
        """:meth:`observe` less the keypoints: a person whose landmarks this frame does not
        take (a bystander between its turns), still there in depth and in front of others.
        The patches painted (for :meth:`restore`) and the joints as projected (occluders
        for :meth:`hide_occluded`)."""
        front = self._front_of(joints_workplane, layout)
        return (self._paint(base, front, noise_m, rng), front.joints) if front is not None else ([], [])

    def _front_of(self, joints_workplane: Mapping[str, FloatArray], layout: KeypointLayout) -> _Front | None:
        """:meth:`_in_front` of the joints ``layout`` has (None: it has none of them)."""
        names = [n for n in joints_workplane if layout.index(n) is not None]
        return self._in_front(joints_workplane, names)[1] if names else None

    def _in_front(self, joints_workplane: Mapping[str, FloatArray], names: list[str]) -> tuple[FloatArray, _Front]:
        """The named joints projected together ((n, 2) pixels, as :meth:`_project` gives them),
        and those in front of the camera, with which of them lie in the image."""
        uv, z = self._project(joints_workplane, names)
        k = self.intrinsics
        patch_px = _JOINT_PATCH_M * k.fx
        joints: list[Projected] = []
        asked: list[int] = []
        shown: list[int] = []
        for i, (name, (u, v), depth_m) in enumerate(zip(names, uv.tolist(), z.tolist(), strict=True)):
            if depth_m > 0.05:
                if 0 <= u < k.width and 0 <= v < k.height:
                    shown.append(len(joints))
                asked.append(i)
                joints.append((name, u, v, depth_m, float(max(3, round(patch_px / depth_m)))))
        return uv, _Front(joints, asked, shown)

    def _paint(self, base: DepthImage, front: _Front, noise_m: float,
               rng: np.random.Generator | None) -> list[Patch]:  # fmt: skip
        """Each joint in the image painted into ``base`` as its surface patch, at its depth
        (one depth draw per joint, in order, as many single draws would give); what it covered."""
        shown = front.shown
        depth_noise = rng.normal(0.0, noise_m, len(shown)).tolist() if noise_m and rng is not None else None
        width, height = self.intrinsics.width, self.intrinsics.height
        data, scale = base.data, base.scale_m
        saved: list[Patch] = []
        for n, i in enumerate(shown):
            _, u, v, depth_m, radius = front.joints[i]
            r = int(radius)
            ru, rv = round(u), round(v)
            rows = slice(max(rv - r, 0), min(rv + r + 1, height))
            cols = slice(max(ru - r, 0), min(ru + r + 1, width))
            saved.append((rows, cols, data[rows, cols].copy()))
            if depth_noise is not None:
                depth_m += depth_noise[n]
            data[rows, cols] = min(max(round(depth_m / scale), 0), 65535)
        return saved

    def projected(self, joints_workplane: Mapping[str, FloatArray], layout: KeypointLayout) -> list[Projected]:
        """The joints of ``layout`` in front of the camera, projected (for :meth:`hide_occluded`
        with poses not made by :meth:`observe`): name, u, v (px), depth (m), patch radius (px)."""
        front = self._front_of(joints_workplane, layout)
        return front.joints if front is not None else []

    def _project(self, joints_workplane: Mapping[str, FloatArray], names: list[str]) -> tuple[FloatArray, FloatArray]:
        """(n, 2) pixels (no distortion) and (n,) depths (m) of the named joints, projected together."""
        k = self.intrinsics
        p_cam = self.camera_from_workplane.apply(np.array([joints_workplane[n] for n in names]))
        z = p_cam[:, 2]
        return np.stack([p_cam[:, 0] / z * k.fx + k.ppx, p_cam[:, 1] / z * k.fy + k.ppy], axis=1), z

    def hide_occluded(self, people: Sequence[tuple[Pose2D, Sequence[Projected]]], confidence: float = 0.05,
                      margin_m: float = 0.03,
                      occluders: Sequence[Sequence[Projected]] = ()) -> list[Pose2D]:  # fmt: skip
        """The poses of several people in one frame (each with its joints as projected: an
        :class:`Observation`'s ``joints``, or :meth:`projected`), with each keypoint that
        another person's nearer joint covers given a low ``confidence``: a pose estimator
        reports a joint it cannot see so (a bystander's arm in front of the operator's
        hand), and the refinery drops it. ``occluders``: the joints of people in view whose
        keypoints are not taken (:meth:`paint`), in front of the others all the same."""
        out = []
        behind = [j for js in occluders for j in js]
        for i, (pose, joints) in enumerate(people):
            others = [j for n, (_, js) in enumerate(people) if n != i for j in js] + behind
            kp = np.array(pose.keypoints, dtype=np.float64)
            for name, u, v, z, _ in joints:
                nearer = z - margin_m
                for _, u2, v2, z2, r2 in others:  # a plain loop: any() over a generator costs twice as much here
                    if z2 < nearer and abs(u - u2) <= r2 and abs(v - v2) <= r2:
                        row = pose.layout.names.index(name)
                        kp[row, 2] = min(kp[row, 2], confidence)
                        break
            out.append(Pose2D(pose.layout, kp, pose.person_id))
        return out

    @staticmethod
    def restore(base: DepthImage, saved: list[Patch]) -> None:
        for rows, cols, old in reversed(saved):
            base.data[rows, cols] = old

    def _draw_body(self, depth: NDArray[np.floating], joints: Mapping[str, FloatArray]) -> None:
        discs: list[tuple[float, FloatArray, float]] = []  # (depth, centre px, radius m)
        p_cam = {name: self.camera_from_workplane.apply(p) for name, p in joints.items()}
        for a, b, radius in _LIMBS:
            if a in p_cam and b in p_cam:
                for s in np.linspace(0.0, 1.0, 24):
                    p = (1 - s) * p_cam[a] + s * p_cam[b]
                    discs.append((float(p[2]), p, radius))
        if {"right_shoulder", "left_shoulder", "right_hip", "left_hip"} <= set(p_cam):
            for s in np.linspace(0.0, 1.0, 12):
                top = 0.5 * (p_cam["right_shoulder"] + p_cam["left_shoulder"])
                bottom = 0.5 * (p_cam["right_hip"] + p_cam["left_hip"])
                p = (1 - s) * top + s * bottom
                discs.append((float(p[2]) + _TORSO_RADIUS_M * 0.5, p, _TORSO_RADIUS_M))
        # Each joint's own surface patch is seen (drawn last), as a sensor sees the skin over it.
        joint_patches = [(float(p[2]), p, _JOINT_PATCH_M) for p in p_cam.values()]
        ordered = sorted(discs, key=lambda d: -d[0]) + sorted(joint_patches, key=lambda d: -d[0])
        for z, p, radius in ordered:  # painter's algorithm: far first
            if z <= 0.05:
                continue
            uv = self.intrinsics.project(p)
            r_px = max(1, round(radius * self.intrinsics.fx / z))
            if np.all(np.isfinite(uv)):
                cv2.circle(depth, (round(uv[0]), round(uv[1])), r_px, z, thickness=-1)

    def keypoints(
        self,
        joints_workplane: Mapping[str, FloatArray],
        layout: KeypointLayout,
        *,
        confidence: float = 0.9,
        noise_px: float = 0.0,
        rng: np.random.Generator | None = None,
        person_id: int | None = None,
    ) -> Pose2D:
        """The 2-D pose a perfect estimator gives for these joints (missing ones (-1, -1, 0))."""
        kp = np.tile([-1.0, -1.0, 0.0], (layout.size, 1))
        gen = rng if rng is not None else np.random.default_rng(0)
        rows = [(i, joints_workplane[name]) for i, name in enumerate(layout.names) if name in joints_workplane]
        if rows:
            index = np.array([i for i, _ in rows])
            uv = self.intrinsics.project(self.camera_from_workplane.apply(np.array([p for _, p in rows])))
            if noise_px > 0:
                uv = uv + gen.normal(0.0, noise_px, uv.shape)
            k = self.intrinsics
            seen = np.isfinite(uv).all(axis=1) & (uv[:, 0] >= 0) & (uv[:, 0] < k.width) & (uv[:, 1] >= 0)
            seen &= uv[:, 1] < k.height
            kp[index[seen], :2] = uv[seen]
            kp[index[seen], 2] = confidence
        return Pose2D(layout, kp, person_id)

    # -- colour -----------------------------------------------------------------------------
    def render_board(
        self,
        board: Board,
        *,
        blur_px: float = 0.0,
        noise: float = 0.0,
        rng: np.random.Generator | None = None,
        px_per_m: float = 2000.0,
        tags: Sequence[tuple[int, tuple[float, float]]] = (),
        tag_dictionary: str = "DICT_4X4_50",
        tag_size_m: float = 0.04,
    ) -> NDArray[np.uint8]:
        """(H, W, 3) BGR image of the board with its four ArUco markers centred on the corners,
        and ``tags``: (marker id, workplane (x, y)) markers of ``tag_dictionary`` lying on the
        board (ArUco-tagged objects).

        Markers are drawn in the board plane, their top edge towards +y (away from the camera).
        """
        texture, texture_to_workplane = board_texture(board, px_per_m)
        margin, h = board.marker_size_m, board.size[1]
        quiet = round(board.marker_size_m * px_per_m) // 6  # the corner markers' white border, around tags too
        for marker_id, (x, y) in tags:
            centre = (round((x + margin) * px_per_m), round((h + margin - y) * px_per_m))
            draw_marker(texture, tag_dictionary, marker_id, centre, round(tag_size_m * px_per_m), quiet)
        r, t = self.camera_from_workplane.rotation, self.camera_from_workplane.translation
        workplane_to_image = self.intrinsics.camera_matrix @ np.column_stack([r[:, 0], r[:, 1], t])
        # Render at 4x and average down, so that edges are anti-aliased like a real sensor's.
        ss = 4
        supersample = np.array([[ss, 0, (ss - 1) / 2], [0, ss, (ss - 1) / 2], [0, 0, 1]])
        k = self.intrinsics
        fine = cv2.warpPerspective(
            texture,
            supersample @ workplane_to_image @ texture_to_workplane,
            (k.width * ss, k.height * ss),
            flags=cv2.INTER_LINEAR,
            borderValue=(90,),
        )
        image = cv2.resize(fine, (k.width, k.height), interpolation=cv2.INTER_AREA)
        if blur_px > 0:
            image = cv2.GaussianBlur(image, (0, 0), blur_px)
        if noise > 0:
            gen = rng if rng is not None else np.random.default_rng(0)
            image = np.clip(image + gen.normal(0.0, noise, image.shape), 0, 255).astype(np.uint8)
        return np.asarray(cv2.cvtColor(image, cv2.COLOR_GRAY2BGR), dtype=np.uint8)


def board_texture(board: Board, px_per_m: float) -> tuple[NDArray[np.uint8], FloatArray]:
    """The board as a grey texture: the table around it (one marker side wide), the board,
    and its four ArUco markers centred on the corners, their top edge towards +y (away from
    the camera); and the (3, 3) homography from texture pixel (column, row, 1) to workplane
    (x, y, 1). The simulated camera warps it; the rendered one lays it on the board."""
    margin = board.marker_size_m
    w, h = board.size
    tex_w, tex_h = round((w + 2 * margin) * px_per_m), round((h + 2 * margin) * px_per_m)
    texture = np.full((tex_h, tex_w), TABLE_GREY, np.uint8)
    inner = (round(margin * px_per_m), round(margin * px_per_m))
    cv2.rectangle(texture, inner, (tex_w - inner[0], tex_h - inner[1]), BOARD_GREY, -1)
    side = round(board.marker_size_m * px_per_m)
    for marker_id, corner in zip(board.marker_ids, board.corners_workplane, strict=True):
        centre = (round((corner[0] + margin) * px_per_m), round((h + margin - corner[1]) * px_per_m))
        draw_marker(texture, board.marker_dictionary, marker_id, centre, side, side // 6)
    # texture pixel (c, r) -> workplane (c/ppm - margin, h + margin - r/ppm)
    texture_to_workplane = np.array([[1 / px_per_m, 0, -margin], [0, -1 / px_per_m, h + margin], [0, 0, 1]])
    return texture, texture_to_workplane


def draw_marker(texture: NDArray[np.uint8], dictionary: str, marker_id: int, centre_px: tuple[int, int],
                side_px: int, quiet: int) -> None:  # fmt: skip
    """ArUco marker ``marker_id`` of ``dictionary``, ``side_px`` wide, centred on ``centre_px``
    (column, row) of a grey ``texture``, on a white quiet zone ``quiet`` pixels wide."""
    (cu, cv), half = centre_px, side_px // 2
    top, left = cv - half, cu - half
    texture[top - quiet : top + side_px + quiet, left - quiet : left + side_px + quiet] = 255
    marker = cv2.aruco.generateImageMarker(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary)),
                                           marker_id, side_px)  # fmt: skip
    texture[top : top + side_px, left : left + side_px] = marker
