"""Geometry of the cell: rigid transforms, camera intrinsics, planes, polygons, depth sampling.

Naming follows the frames: ``camera_from_workplane`` maps points given in the workplane frame
into the camera frame; ``p_camera`` is a point in the camera frame. Units are metres and radians.
"""

from modalities.geometry.depth import DepthImage, robust_depth
from modalities.geometry.intrinsics import CameraIntrinsics, DistortionModel
from modalities.geometry.plane import Plane, RayHit, RayMiss, intersect_ray
from modalities.geometry.polygon import points_in_polygon
from modalities.geometry.transform import RigidTransform

__all__ = [
    "CameraIntrinsics",
    "DepthImage",
    "DistortionModel",
    "Plane",
    "RayHit",
    "RayMiss",
    "RigidTransform",
    "intersect_ray",
    "points_in_polygon",
    "robust_depth",
]
