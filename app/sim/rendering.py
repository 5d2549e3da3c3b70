"""The simulated cell as its RGB-D camera sees it, rendered by pybullet's CPU renderer
(TinyRenderer) from the physics world (:class:`~app.sim.physics.PhysicsCell`): the table, the
board with its four ArUco corner markers as a texture, each object as a box of its class's
size carrying the ArUco tag the cell's detector reads (``perception.objects``), and the
Panda with the URDF's meshes, which hides what lies behind it.

People are not rendered: a simulated operator's keypoints enter the perception pipeline
after the pose estimator (:class:`~app.sim.cell.SimulatedCell`), and their bodies enter the
depth image as the simulated camera's capsules. The pose estimator itself is exercised on
photographs and recorded frames only.

The image is the pinhole camera of the cell's intrinsics (distortion is not rendered) at
the cell's camera pose (``camera.pose``), or at a calibration's. Depth is the distance along
the optical axis (as a RealSense's aligned depth), 0 where nothing is hit (the table is the
plane z = 0 around the board); sensor noise is
added from a seeded generator: ``DEPTH_NOISE_M`` on depth, ``COLOUR_NOISE`` grey levels on
colour.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np
from numpy.typing import NDArray

from app.cell import CellConfig
from app.sim import panda
from app.sim.camera import TABLE_GREY, SimulatedCamera, board_texture, draw_marker
from modalities.cameras import RgbdFrame
from modalities.geometry.depth import DepthImage
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.geometry.transform import RigidTransform
from modalities.perception import ArucoObjectsConfig

if TYPE_CHECKING:
    from app.sim.physics import PhysicsCell

NEAR_M, FAR_M = 0.05, 8.0  # the renderer's clipping planes; nothing nearer or farther has depth
TAG_SIZE_M = 0.04  # an object's ArUco tag (as the sample session's), on a white card on its top
TEXTURE_PX_PER_M = 1000.0  # the board texture's resolution: 1 mm a texel
# TinyRenderer's rows are off against its columns, and its textures against its silhouettes:
# with rows shifted by half a pixel the silhouettes of squares land within 0.1 px of their
# projection but their textures 0.85 px too high; shifted by 1.35 px the board's markers
# land within 0.1 px of the exact warp of SimulatedCamera.render_board (phase correlation),
# the silhouettes (the arm's outline, an object's sides, depth edges) 0.85 px low. What the
# detectors read is the texture: textures are right.
ROW_OFFSET_PX = 1.35
DEPTH_NOISE_M = 0.002
COLOUR_NOISE = 2.0
OBJECT_GREY = 150  # an object's sides and top around its tag
BOARD_CELLS = 24  # the board's picture, in 24 x 24 squares (see _quad)
_HIDDEN = (0.0, 0.0, -100.0)  # where the picture of an object no longer in the world goes


def object_tags(cell: CellConfig) -> dict[str, int]:
    """Object instance id -> the ArUco marker id it carries: the cell's detector's markers of
    its class (``perception.objects.markers``), given in marker order to the cell's objects of
    that class in file order. Empty when the cell's detector reads no ArUco markers; an
    object whose class has no marker left carries none (the detector does not see it)."""
    config = cell.perception.objects
    if not isinstance(config, ArucoObjectsConfig):
        return {}
    free: dict[str, list[int]] = {}
    for marker_id, class_id in sorted(config.markers.items()):
        free.setdefault(class_id, []).append(marker_id)
    return {o.id: free[o.class_id].pop(0) for o in cell.objects if free.get(o.class_id)}


class CellRenderer:
    """RGB-D images of ``physics`` from the cell's camera (or ``camera_from_workplane``).

    The pictures of the board and of the objects are bodies without collision shapes in the
    physics world (they change nothing there); before each image each object's picture is
    put where its body is.

    Attributes:
        intrinsics: the image's (the cell's camera's by default).
        camera_from_workplane: where the camera is.
        depth_scale_m: metres per unit of the 16-bit depth image.
    """

    def __init__(self, physics: PhysicsCell, cell: CellConfig, rng: np.random.Generator, *,
                 camera_from_workplane: RigidTransform | None = None,
                 intrinsics: CameraIntrinsics | None = None) -> None:  # fmt: skip
        if not physics.visuals:
            raise ValueError("the physics world was made without the Panda's visual meshes: PhysicsCell(visuals=True)")
        self.physics, self.rng = physics, rng
        self.intrinsics = intrinsics or cell.camera.intrinsics
        self.camera_from_workplane = camera_from_workplane or cell.camera.camera_from_workplane
        self.depth_scale_m = cell.camera.depth_scale_m
        self.dictionary = cell.perception.objects.dictionary if isinstance(cell.perception.objects,
                                                                           ArucoObjectsConfig) else ""  # fmt: skip
        self._textures = tempfile.TemporaryDirectory(prefix="pointing-render-")  # pybullet loads textures from files
        self._view = _view_matrix(self.camera_from_workplane)
        self._projection = _projection_matrix(self.intrinsics)
        p = physics.p
        for body in (physics.board, *(b.uid for b in physics.bodies.values())):  # pybullet draws a body
            p.changeVisualShape(body, -1, rgbaColor=[1, 1, 1, 0])  # without a visual shape as its collision box
        # the table, the plane z = 0 around the board, is not drawn (it would be most of the
        # pixels' cost): where the renderer hits nothing, the table's depth and grey go in
        self._table_m = SimulatedCamera(self.intrinsics, self.camera_from_workplane).table_depth_m()
        self._table_seen = np.isfinite(self._table_m)  # the pixels that see the table at all
        texture, texture_to_workplane = board_texture(cell.board, TEXTURE_PX_PER_M)
        rows, columns = texture.shape
        x0, y1, _ = texture_to_workplane @ [-0.5, -0.5, 1.0]  # the texture's outer edges (texel centres are whole)
        x1, y0, _ = texture_to_workplane @ [columns - 0.5, rows - 0.5, 1.0]
        quad = _quad(x0, y0, x1, y1, 0.0005, (0.0, 0.0, 1.0, 1.0), cells=BOARD_CELLS)
        self._board = self._body(quad, texture, "board")
        self.tags = {object_id: tag for object_id, tag in object_tags(cell).items() if object_id in physics.bodies}
        self._pictures = {object_id: self._object(object_id) for object_id in physics.bodies}

    def _body(self, mesh: tuple[list[list[float]], list[list[float]], list[int]], texture: NDArray[np.uint8],
              name: str) -> int:  # fmt: skip
        p = self.physics.p
        vertices, uvs, indices = mesh
        shape = p.createVisualShape(p.GEOM_MESH, vertices=vertices, indices=indices, uvs=uvs,
                                    normals=_normals(vertices, indices))  # fmt: skip
        body = int(p.createMultiBody(0.0, -1, shape, [0.0, 0.0, 0.0]))
        path = Path(self._textures.name) / f"{name}.png"
        cv2.imwrite(str(path), texture)
        p.changeVisualShape(body, -1, textureUniqueId=p.loadTexture(str(path)), rgbaColor=[1, 1, 1, 1])
        return body

    def _object(self, object_id: str) -> int:
        """The picture of an object: a box of its size, grey, with its tag (if any) on a card
        lying on its top."""
        length, width, height = self.physics.bodies[object_id].size
        side = 64
        texture = np.full((side, 2 * side), OBJECT_GREY, np.uint8)  # left half: the box; right: the tag
        tag = self.tags.get(object_id)
        if tag is not None:  # the marker is 3/4 of the card, its white border 1/8 a side (a card 5.3 cm wide)
            texture[:, side:] = 255
            draw_marker(texture, self.dictionary, tag, (side + side // 2, side // 2), side * 3 // 4, side // 8)
        card_m = TAG_SIZE_M * 4 / 3
        vertices, uvs, indices = _box(length, width, height, (0.25, 0.5))
        if tag is not None:  # the card, its top edge towards the object's +y
            card = _quad(-card_m / 2, -card_m / 2, card_m / 2, card_m / 2, height / 2 + 0.0005, (0.5, 0.0, 1.0, 1.0))
            vertices, uvs, indices = vertices + card[0], uvs + card[1], indices + [len(vertices) + i for i in card[2]]
        return self._body((vertices, uvs, indices), texture, f"object-{object_id}")

    def render(self) -> tuple[NDArray[np.uint8], DepthImage]:
        """(H, W, 3) RGB and the aligned depth, of the world as it is now."""
        p, k = self.physics.p, self.intrinsics
        for object_id, picture in self._pictures.items():
            body = self.physics.bodies.get(object_id)
            position, orientation = (p.getBasePositionAndOrientation(body.uid) if body is not None
                                     else (_HIDDEN, (0.0, 0.0, 0.0, 1.0)))  # fmt: skip
            p.resetBasePositionAndOrientation(picture, position, orientation)
        _, _, rgba, zbuffer, _ = p.getCameraImage(k.width, k.height, viewMatrix=self._view,
                                                  projectionMatrix=self._projection, renderer=p.ER_TINY_RENDERER,
                                                  shadow=0, flags=p.ER_NO_SEGMENTATION_MASK)  # fmt: skip
        z = np.asarray(zbuffer, dtype=np.float64).reshape(k.height, k.width)
        missed = z >= 1.0
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)[..., :3].astype(np.float32)
        rgb[missed & self._table_seen] = TABLE_GREY
        rgb += COLOUR_NOISE * self.rng.standard_normal(rgb.shape, dtype=np.float32)
        colour = np.clip(rgb, 0, 255).astype(np.uint8)
        metres = np.where(missed, self._table_m, FAR_M * NEAR_M / (FAR_M - (FAR_M - NEAR_M) * z))
        metres += DEPTH_NOISE_M * self.rng.standard_normal(metres.shape, dtype=np.float32)
        units = np.where(np.isfinite(metres), np.round(metres / self.depth_scale_m), 0)
        return colour, DepthImage(np.clip(units, 0, 65535).astype(np.uint16), self.depth_scale_m)

    def frame(self, stamp: float) -> RgbdFrame:
        colour, depth = self.render()
        return RgbdFrame(stamp, colour, depth)

    def close(self) -> None:
        self._textures.cleanup()


class RenderedCamera:
    """The :class:`~modalities.cameras.Camera` port on the rendered simulated cell: the cell's
    objects where its file puts them, the Panda parked out of the camera's way
    (:data:`~app.sim.panda.PARKED`, as a cell is calibrated), seen ``fps`` times a second
    (``stamp``: seconds since the first frame). It never ends by itself.

    Attributes:
        intrinsics, frame_id, depth_scale_m: the cell's camera's.
    """

    def __init__(self, cell: CellConfig, fps: float = 30.0, seed: int = 0) -> None:
        from app.sim.physics import PhysicsCell

        self.physics = PhysicsCell(cell, cell.objects, visuals=True)
        self.physics.place_arm(panda.PARKED)
        self.renderer = CellRenderer(self.physics, cell, np.random.default_rng(seed))
        self.intrinsics, self.frame_id = self.renderer.intrinsics, cell.camera.frame
        self.depth_scale_m = self.renderer.depth_scale_m
        self.fps, self.count = fps, 0

    def read(self) -> RgbdFrame:
        frame = self.renderer.frame(self.count / self.fps)
        self.count += 1
        self.physics.step(1.0 / self.fps, moving=False)
        return frame

    def close(self) -> None:
        self.renderer.close()
        self.physics.close()


def _view_matrix(camera_from_workplane: RigidTransform) -> list[float]:
    """OpenGL's view matrix (column-major) of a camera whose optical frame (x right, y down,
    z forward) is ``camera_from_workplane``: OpenGL's camera looks along -z with y up."""
    view = np.eye(4)
    flip = np.diag([1.0, -1.0, -1.0])
    view[:3, :3] = flip @ camera_from_workplane.rotation
    view[:3, 3] = flip @ camera_from_workplane.translation
    return [float(x) for x in view.T.reshape(-1)]


def _projection_matrix(k: CameraIntrinsics) -> list[float]:
    """OpenGL's projection (column-major) of the pinhole ``k``: pixel (u, v) of a point is
    ``fx X / Z + ppx``, ``fy Y / Z + ppy`` with pixel centres at whole numbers, for what
    TinyRenderer paints from a texture (see ``ROW_OFFSET_PX``)."""
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = 2 * k.fx / k.width, 2 * k.fy / k.height
    m[0, 2], m[1, 2] = 1 - 2 * k.ppx / k.width, 2 * (k.ppy + ROW_OFFSET_PX) / k.height - 1
    m[2, 2], m[2, 3] = -(FAR_M + NEAR_M) / (FAR_M - NEAR_M), -2 * FAR_M * NEAR_M / (FAR_M - NEAR_M)
    m[3, 2] = -1.0
    return [float(x) for x in m.T.reshape(-1)]


Mesh = tuple[list[list[float]], list[list[float]], list[int]]


def _quad(x0: float, y0: float, x1: float, y1: float, z: float, part: tuple[float, float, float, float],
          cells: int = 1) -> Mesh:  # fmt: skip
    """A horizontal rectangle facing up, showing ``part`` of its texture (left, top, right,
    bottom, as fractions of the image's width and height) with the image's top towards
    ``y1`` (away from the camera), in ``cells`` x ``cells`` squares: TinyRenderer maps a
    texture linearly in the image, not in perspective, so a texture on one large triangle
    comes out millimetres off in its middle. TinyRenderer's v = 0 is an image's bottom row."""
    left, top, right, bottom = part
    steps = np.linspace(0.0, 1.0, cells + 1)
    vertices = [[x0 + (x1 - x0) * a, y0 + (y1 - y0) * b, z] for b in steps for a in steps]
    uvs = [[left + (right - left) * a, 1 - bottom + (bottom - top) * b] for b in steps for a in steps]
    indices = []
    for row in range(cells):
        for col in range(cells):
            i = row * (cells + 1) + col
            indices += [i, i + 1, i + cells + 2, i, i + cells + 2, i + cells + 1]
    return vertices, uvs, indices


def _box(length: float, width: float, height: float, uv: tuple[float, float]) -> Mesh:
    """A box centred on its body's origin, every face one texel ``uv``."""
    hx, hy, hz = length / 2, width / 2, height / 2
    corners = [[sx * hx, sy * hy, sz * hz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)]
    faces = [(4, 5, 7, 6), (0, 2, 3, 1), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]  # outward
    vertices: list[list[float]] = []
    indices: list[int] = []
    for a, b, c, d in faces:
        base = len(vertices)
        vertices += [corners[a], corners[b], corners[c], corners[d]]
        indices += [base, base + 1, base + 2, base, base + 2, base + 3]
    return vertices, [list(uv)] * len(vertices), indices


def _normals(vertices: list[list[float]], indices: list[int]) -> list[list[float]]:
    """Each vertex's normal: its (first) triangle's (the meshes here have flat faces)."""
    v = np.asarray(vertices, dtype=np.float64)
    normals = np.zeros_like(v)
    for i in range(0, len(indices), 3):
        a, b, c = indices[i : i + 3]
        n = np.cross(v[b] - v[a], v[c] - v[a])
        n /= np.linalg.norm(n) or 1.0
        for j in (a, b, c):
            if not normals[j].any():
                normals[j] = n
    return normals.tolist()
