"""The one place for ROS message conversions: domain types <-> messages.

Class ids become the reference's ``int16`` ids by their index in the cell's classes (-1: any).
Poses are in the robot base frame (the cell's ``robot.base_frame``) with identity orientation unless given.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import Point, PointStamped, Pose, PoseWithCovariance, Quaternion, TransformStamped
from pointing_cell_msgs.msg import Detection as DetectionMsg
from pointing_cell_msgs.msg import DetectionArray, OpenDRPose2D, PersonPointer, PersonPointerArray
from pointing_cell_msgs.msg import SnapGoal as SnapGoalMsg
from pointing_cell_msgs.msg import SnapResult as SnapResultMsg
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String

from modalities.detection import Detection
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.geometry.transform import RigidTransform
from modalities.keypoints import Pose2D, layout
from modalities.refinery import GesturePoint
from skills.robot import RobotFailure, RobotState, Vec3
from skills.snap.goal import SnapGoal, SnapResult, TargetType
from skills.snap.posterior import Belief

WORKPLANE_FRAME = "workplane"
# OpenDR Lightweight OpenPose keypoint names, in the reference's order (openpose18)
OPENDR_NAMES = ("nose", "neck", "r_sho", "r_elb", "r_wri", "l_sho", "l_elb", "l_wri", "r_hip", "r_knee", "r_ank",
                "l_hip", "l_knee", "l_ank", "r_eye", "l_eye", "r_ear", "l_ear")  # fmt: skip


def pose_msg(p: Vec3) -> Pose:
    return Pose(position=Point(*p), orientation=Quaternion(0.0, 0.0, 0.0, 1.0))


def vec3(pose: Pose) -> Vec3:
    return (float(pose.position.x), float(pose.position.y), float(pose.position.z))


def class_index(classes: Sequence[str], class_id: str | None) -> int:
    """The reference's int16 id of a class (its index in the cell's classes), -1 for none."""
    return classes.index(class_id) if class_id in classes else -1


def snap_goal_msg(goal: SnapGoal, classes: Sequence[str]) -> SnapGoalMsg:
    return SnapGoalMsg(group_id=class_index(classes, goal.group), target_type=goal.target.value,
                       group=goal.group or "", area=goal.area or "", timeout_s=goal.timeout_s or 0.0,
                       among=list(goal.among or ()), outside_areas=goal.outside_areas)  # fmt: skip


def snap_goal(msg: SnapGoalMsg, classes: Sequence[str]) -> SnapGoal:
    """Our fields first; a reference client sends only ``group_id``."""
    group = msg.group or (classes[msg.group_id] if 0 <= msg.group_id < len(classes) else None)
    target = TargetType(msg.target_type) if msg.target_type else TargetType.OBJECT
    return SnapGoal(target, group, msg.area or None, msg.timeout_s or None, tuple(msg.among) or None,
                    bool(msg.outside_areas))  # fmt: skip


def snap_result_msg(result: SnapResult, classes: Sequence[str], base_from_workplane: RigidTransform) -> SnapResultMsg:
    """The answer as the reference's message: its pose in the robot base frame."""
    target_pose = PoseWithCovariance(pose=pose_msg(to_frame(base_from_workplane, result.p_workplane)))
    return SnapResultMsg(
        target_id=class_index(classes, result.class_id), is_group=result.is_group, target_pose=target_pose,
        target=result.target_id, target_class=result.class_id or "", confidence=result.confidence,
        fallback=result.fallback, unsure=result.unsure, candidates=[b.id for b in result.posterior],
        candidate_classes=[b.class_id or "" for b in result.posterior], probabilities=[b.p for b in result.posterior],
        candidates_x=[b.xy[0] for b in result.posterior], candidates_y=[b.xy[1] for b in result.posterior],
        reason=result.reason,
    )  # fmt: skip


def snap_target(goal: Any, workplane_from_base: RigidTransform) -> SnapResult:
    """The selected object a ``Pick`` or ``Give`` goal carries (ours: instance id and class),
    its pose (base frame on the wire) back in the workplane frame."""
    p_workplane = to_frame(workplane_from_base, vec3(goal.pose))
    return SnapResult(goal.target, TargetType.OBJECT, goal.target_class or None, p_workplane, False, 1.0, "goal")


def snap_result(msg: SnapResultMsg, target: TargetType, strategy: str, workplane_from_base: Any) -> SnapResult:
    p_workplane = to_frame(workplane_from_base, vec3(msg.target_pose.pose))
    posterior = tuple(Belief(i, float(p), (float(bx), float(by)), c or None) for i, c, p, bx, by in
                      zip(msg.candidates, msg.candidate_classes, msg.probabilities, msg.candidates_x, msg.candidates_y,
                          strict=True))  # fmt: skip
    return SnapResult(msg.target, target, msg.target_class or None, p_workplane, msg.is_group,
                      float(msg.confidence), strategy, fallback=msg.fallback, posterior=posterior,
                      unsure=bool(msg.unsure), reason=msg.reason)  # fmt: skip


def point_stamped(p: Vec3, frame: str, stamp: Any) -> PointStamped:
    out = PointStamped(point=Point(*p))
    out.header.frame_id, out.header.stamp = frame, stamp
    return out


def opendr_pose(msg: OpenDRPose2D) -> Pose2D:
    """OpenDR's pose message (keypoint names, pixels; missing: (-1, -1)) as an ``openpose18``
    :class:`Pose2D` (missing keypoints stay missing: confidence 0)."""
    kps = np.zeros((len(OPENDR_NAMES), 3))
    kps[:, :2] = -1.0
    for k in msg.keypoint_list:
        if k.kpt_name in OPENDR_NAMES and k.x >= 0 and k.y >= 0:
            kps[OPENDR_NAMES.index(k.kpt_name)] = (k.x, k.y, 1.0)
    return Pose2D(layout("openpose18"), kps, person_id=int(msg.pose_id) if msg.pose_id >= 0 else None)


def failure(text: str) -> RobotFailure:
    """A failure reason sent as text back to its enum (unknown text: ABORTED)."""
    for f in RobotFailure:
        if f.value == text or f.name == text:
            return f
    return RobotFailure.ABORTED


def detections_msg(found: Sequence[Detection], stamp: Any, base_frame: str,
                   base_from_workplane: RigidTransform) -> DetectionArray:  # fmt: skip
    """The detections (workplane frame) in the robot's base frame, named ``base_frame`` (the
    cell's ``robot.base_frame``), as the message says."""
    out = DetectionArray(detections=[DetectionMsg(d.class_id, d.instance_id,
                                                  Point(*to_frame(base_from_workplane, d.p_workplane)), d.score)
                                     for d in found])  # fmt: skip
    out.header.frame_id, out.header.stamp = base_frame, stamp
    return out


def detections(msg: DetectionArray, stamp: float, workplane_from_base: RigidTransform) -> list[Detection]:
    """The detections (base frame on the wire) in the workplane frame, stamped on the
    receiver's clock (``stamp``)."""
    return [Detection(d.class_id, d.instance_id, to_frame(workplane_from_base, (d.p_base.x, d.p_base.y, d.p_base.z)),
                      float(d.score), stamp) for d in msg.detections]  # fmt: skip


def to_frame(target_from_source: RigidTransform, p: Vec3) -> Vec3:
    """``p`` (source frame) in the target frame: the one conversion between the workplane
    frame the cell works in and the base frame on the wire."""
    x, y, z = (float(v) for v in target_from_source.apply(p))
    return x, y, z


def gesture_point(msg: PointStamped, arm: str, stamp: float, base_from_workplane: Any) -> GesturePoint:
    """A pointer message (workplane frame) as the snap strategies' gesture point, stamped on
    the receiver's clock."""
    p = (float(msg.point.x), float(msg.point.y), float(msg.point.z))
    p_base = tuple(float(v) for v in base_from_workplane.apply(p))
    nan = (float("nan"),) * 3
    return GesturePoint(0, arm, stamp, p, nan, (p_base[0], p_base[1], p_base[2]), (p,))


def people_msg(points: Sequence[GesturePoint], operator: int | None, stamp: Any) -> PersonPointerArray:
    """Every tracked person's gesture points (workplane frame), the operator's marked."""
    msg = PersonPointerArray(pointers=[
        PersonPointer(person_id=p.person_id, arm=p.arm, point=Point(*p.p_workplane), operator=p.person_id == operator)
        for p in points
    ])  # fmt: skip
    msg.header.stamp, msg.header.frame_id = stamp, WORKPLANE_FRAME
    return msg


_ENCODINGS = {"rgb8": (np.uint8, 3), "bgr8": (np.uint8, 3), "mono8": (np.uint8, 1), "16UC1": (np.uint16, 1),
              "mono16": (np.uint16, 1), "32FC1": (np.float32, 1)}  # fmt: skip


def image_array(msg: Image) -> np.ndarray:
    """A ``sensor_msgs/Image`` as an array (H, W) or (H, W, 3), RGB for colour (no cv_bridge).

    Raises:
        ValueError: an encoding we do not read.
    """
    if msg.encoding not in _ENCODINGS:
        raise ValueError(f"image encoding {msg.encoding!r} is not one of {', '.join(_ENCODINGS)}")
    dtype, channels = _ENCODINGS[msg.encoding]
    dt = np.dtype(dtype).newbyteorder(">" if msg.is_bigendian else "<")
    row = np.frombuffer(msg.data, dtype=dt).reshape(msg.height, msg.step // dt.itemsize)
    data = row[:, : msg.width * channels].reshape(msg.height, msg.width, channels) if channels > 1 else \
        row[:, : msg.width]  # fmt: skip
    if msg.encoding == "bgr8":
        data = data[:, :, ::-1]
    return np.ascontiguousarray(data.astype(dtype))


def image_msg(array: np.ndarray, encoding: str, frame: str, stamp: Any) -> Image:
    """An array as a ``sensor_msgs/Image`` (``rgb8`` colour or ``16UC1`` depth)."""
    out = Image(height=array.shape[0], width=array.shape[1], encoding=encoding, is_bigendian=0)
    out.step = array.shape[1] * array.dtype.itemsize * (array.shape[2] if array.ndim == 3 else 1)
    out.data = np.ascontiguousarray(array).astype(array.dtype.newbyteorder("<")).tobytes()
    out.header.frame_id, out.header.stamp = frame, stamp
    return out


def intrinsics(msg: CameraInfo) -> CameraIntrinsics:
    """``sensor_msgs/CameraInfo`` as our intrinsics: ``plumb_bob`` is Brown-Conrady, an empty
    model none; RealSense's own model names are read as they are.

    Raises:
        ValueError: a distortion model we do not know.
    """
    from modalities.geometry.intrinsics import DistortionModel

    d = list(msg.D) + [0.0] * (5 - len(msg.D))
    name = msg.distortion_model or "none"
    model = DistortionModel.BROWN_CONRADY if name == "plumb_bob" else DistortionModel(name)
    return CameraIntrinsics(int(msg.width), int(msg.height), float(msg.K[0]), float(msg.K[4]), float(msg.K[2]),
                            float(msg.K[5]), model, (d[0], d[1], d[2], d[3], d[4]))  # fmt: skip


def camera_info(k: CameraIntrinsics, frame: str, stamp: Any) -> CameraInfo:
    from modalities.geometry.intrinsics import DistortionModel

    name = "plumb_bob" if k.model is DistortionModel.BROWN_CONRADY else k.model.value
    out = CameraInfo(width=k.width, height=k.height, distortion_model=name, D=list(k.coeffs),
                     K=[k.fx, 0.0, k.ppx, 0.0, k.fy, k.ppy, 0.0, 0.0, 1.0],
                     P=[k.fx, 0.0, k.ppx, 0.0, 0.0, k.fy, k.ppy, 0.0, 0.0, 0.0, 1.0, 0.0])  # fmt: skip
    out.header.frame_id, out.header.stamp = frame, stamp
    return out


def transform_stamped(parent_from_child: RigidTransform, parent: str, child: str, stamp: Any) -> TransformStamped:
    """The pose of frame ``child`` in frame ``parent`` (tf2's parent -> child transform)."""
    out = TransformStamped()
    out.header.frame_id, out.header.stamp, out.child_frame_id = parent, stamp, child
    t = parent_from_child.translation
    x, y, z, w = parent_from_child.quaternion_xyzw
    out.transform.translation.x, out.transform.translation.y, out.transform.translation.z = (float(v) for v in t)
    out.transform.rotation.x, out.transform.rotation.y = float(x), float(y)
    out.transform.rotation.z, out.transform.rotation.w = float(z), float(w)
    return out


def opendr_pose_msg(pose: Pose2D, stamp: Any, frame: str) -> OpenDRPose2D:
    """An ``openpose18`` pose as OpenDR's message (missing keypoints: (-1, -1))."""
    from pointing_cell_msgs.msg import OpenDRPose2DKeypoint

    kps = []
    for name, (u, v, c) in zip(OPENDR_NAMES, pose.keypoints, strict=True):
        x, y = (round(float(u)), round(float(v))) if c > 0 and u >= 0 and v >= 0 else (-1, -1)
        kps.append(OpenDRPose2DKeypoint(kpt_name=name, x=x, y=y))
    out = OpenDRPose2D(pose_id=pose.person_id if pose.person_id is not None else -1, conf=1.0, keypoint_list=kps)
    out.header.frame_id, out.header.stamp = frame, stamp
    return out


ROBOT_STATE = "robot_state"  # latched: what the robot holds, as the robot knows it


def robot_state_msg(state: RobotState) -> String:
    """What the gripper holds (instance id and class, or nulls), as JSON."""
    import json

    return String(data=json.dumps({"holding": state.holding, "holding_class": state.holding_class}))


def held(msg: String) -> tuple[str, str | None] | None:
    """``(instance id, class)`` of what a ``robot_state`` message says is held, or None
    (nothing held, or a message that is not the robot's state)."""
    import json

    try:
        data = json.loads(msg.data)
    except ValueError:
        return None
    holding = data.get("holding") if isinstance(data, dict) else None
    if not isinstance(holding, str):
        return None
    cls = data.get("holding_class")
    return holding, cls if isinstance(cls, str) else None
