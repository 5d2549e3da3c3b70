"""The one place for ROS message conversions: domain types <-> messages.

Class ids become the reference's ``int16`` ids by their index in the cell's classes (-1: any),
and travel as names beside them: a receiver goes by the name, and refuses a message whose index
names another class in its own cell file (two nodes on different cell files never disagree
silently). Every pose on the wire is stamped with its frame: ours go out in the robot base frame
(the cell's ``robot.base_frame``) with identity orientation; what comes in is brought into the
workplane frame by ``workplane_from(frame)`` (:class:`app.ros.frames.CellFrames`), which refuses a
frame nobody can place.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import (
    Point,
    PointStamped,
    Pose,
    PoseStamped,
    PoseWithCovarianceStamped,
    Quaternion,
    Transform,
    TransformStamped,
)
from pointing_cell_msgs.msg import Detection as DetectionMsg
from pointing_cell_msgs.msg import (
    DetectionArray,
    OpenDRPose2D,
    PersonPointer,
    PersonPointerArray,
    Question,
    Transcript,
    TreeSnapshot,
)
from pointing_cell_msgs.msg import RobotState as RobotStateMsg
from pointing_cell_msgs.msg import SnapGoal as SnapGoalMsg
from pointing_cell_msgs.msg import SnapResult as SnapResultMsg
from pointing_cell_msgs.msg import Utterance as UtteranceMsg
from sensor_msgs.msg import CameraInfo, Image, JointState

from modalities.detection import Detection
from modalities.geometry.intrinsics import CameraIntrinsics
from modalities.geometry.transform import RigidTransform
from modalities.keypoints import Pose2D, layout
from modalities.refinery import GesturePoint
from modalities.speech import Utterance
from skills.robot import ArmPose, RobotFailure, RobotState, Vec3
from skills.snap.goal import SnapGoal, SnapResult, TargetType
from skills.snap.posterior import Belief

WORKPLANE_FRAME = "workplane"
WorkplaneFrom = Callable[[str], RigidTransform]  # a frame's name -> workplane_from_frame (raises LookupError)
# OpenDR Lightweight OpenPose keypoint names, in the reference's order (openpose18)
OPENDR_NAMES = ("nose", "neck", "r_sho", "r_elb", "r_wri", "l_sho", "l_elb", "l_wri", "r_hip", "r_knee", "r_ank",
                "l_hip", "l_knee", "l_ank", "r_eye", "l_eye", "r_ear", "l_ear")  # fmt: skip


def pose_msg(p: Vec3) -> Pose:
    return Pose(position=Point(*p), orientation=Quaternion(0.0, 0.0, 0.0, 1.0))


def pose_stamped(p: Vec3, frame: str, stamp: Any) -> PoseStamped:
    out = PoseStamped(pose=pose_msg(p))
    out.header.frame_id, out.header.stamp = frame, stamp
    return out


def vec3(pose: Pose) -> Vec3:
    return (float(pose.position.x), float(pose.position.y), float(pose.position.z))


def in_workplane(p: Vec3, frame: str, workplane_from: WorkplaneFrom) -> Vec3:
    """``p``, stamped ``frame``, in the workplane frame.

    Raises:
        LookupError: nobody can place ``frame`` (the message says why).
    """
    return to_frame(workplane_from(frame), p)


def class_name(classes: Sequence[str], index: int, name: str) -> str | None:
    """The class a message names (``name``, its ``index`` beside it), or None for none.

    Raises:
        ValueError: the index names another class in this cell file (or the name is not one of
            its classes): the two nodes' cell files disagree.
    """
    if not name:
        return classes[index] if 0 <= index < len(classes) else None
    if name not in classes:
        raise ValueError(f"class {name!r} is not in this node's cell file (its classes: {', '.join(classes)})")
    if index >= 0 and (index >= len(classes) or classes[index] != name):
        ours = classes[index] if index < len(classes) else "none"
        raise ValueError(f"class {name!r} came with id {index}, which is {ours!r} in this node's cell file: "
                         "the nodes' cell files disagree")  # fmt: skip
    return name


def class_index(classes: Sequence[str], class_id: str | None) -> int:
    """The reference's int16 id of a class (its index in the cell's classes), -1 for none."""
    return classes.index(class_id) if class_id in classes else -1


def snap_goal_msg(goal: SnapGoal, classes: Sequence[str]) -> SnapGoalMsg:
    return SnapGoalMsg(group_id=class_index(classes, goal.group), target_type=goal.target.value,
                       group=goal.group or "", area=goal.area or "", timeout_s=goal.timeout_s or 0.0,
                       among=list(goal.among or ()), outside_areas=goal.outside_areas)  # fmt: skip


def snap_goal(msg: SnapGoalMsg, classes: Sequence[str]) -> SnapGoal:
    """Our fields first; a reference client sends only ``group_id``.

    Raises:
        ValueError: the group's name and id disagree (:func:`class_name`; a group that is not
            a class goes by its name).
    """
    group = msg.group if msg.group and msg.group not in classes else class_name(classes, msg.group_id, msg.group)
    target = TargetType(msg.target_type) if msg.target_type else TargetType.OBJECT
    return SnapGoal(target, group, msg.area or None, msg.timeout_s or None, tuple(msg.among) or None,
                    bool(msg.outside_areas))  # fmt: skip


def snap_result_msg(result: SnapResult, classes: Sequence[str], base_frame: str, base_from_workplane: RigidTransform,
                    stamp: Any) -> SnapResultMsg:  # fmt: skip
    """The answer as the reference's message: its pose stamped in the robot base frame
    (``base_frame``); the candidates' positions stay in the workplane frame."""
    target_pose = PoseWithCovarianceStamped()
    target_pose.header.frame_id, target_pose.header.stamp = base_frame, stamp
    target_pose.pose.pose = pose_msg(to_frame(base_from_workplane, result.p_workplane))
    return SnapResultMsg(
        target_id=class_index(classes, result.class_id), is_group=result.is_group, target_pose=target_pose,
        target=result.target_id, target_class=result.class_id or "", confidence=result.confidence,
        fallback=result.fallback, unsure=result.unsure, candidates=[b.id for b in result.posterior],
        candidate_classes=[b.class_id or "" for b in result.posterior], probabilities=[b.p for b in result.posterior],
        candidates_x=[b.xy[0] for b in result.posterior], candidates_y=[b.xy[1] for b in result.posterior],
        reason=result.reason,
    )  # fmt: skip


def snap_target(goal: Any, classes: Sequence[str], workplane_from: WorkplaneFrom) -> SnapResult:
    """The selected object a ``Pick`` or ``Give`` goal carries (ours: instance id and class),
    its stamped pose in the workplane frame.

    Raises:
        LookupError: the pose's frame cannot be placed; ValueError: the class's name and id
            disagree.
    """
    p_workplane = in_workplane(vec3(goal.pose.pose), goal.pose.header.frame_id, workplane_from)
    cls = class_name(classes, goal.target_id, goal.target_class)
    return SnapResult(goal.target, TargetType.OBJECT, cls, p_workplane, False, 1.0, "goal")


def snap_result(msg: SnapResultMsg, target: TargetType, strategy: str, classes: Sequence[str],
                workplane_from: WorkplaneFrom) -> SnapResult:  # fmt: skip
    """A snap server's answer, its stamped pose in the workplane frame.

    Raises:
        LookupError: the pose's frame cannot be placed; ValueError: the class's name and id
            disagree.
    """
    p_workplane = in_workplane(vec3(msg.target_pose.pose.pose), msg.target_pose.header.frame_id, workplane_from)
    if msg.target_class:
        class_name(classes, msg.target_id, msg.target_class)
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


def joint_state_msg(pose: ArmPose, stamp: Any) -> JointState:
    """Where each joint of the arm is (rad; m for a finger), by the URDF's joint names."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = [name for name, _ in pose.joints]
    msg.position = [q for _, q in pose.joints]
    return msg


def failure(text: str) -> RobotFailure:
    """A failure reason sent as text back to its enum (unknown text: ABORTED)."""
    for f in RobotFailure:
        if f.value == text or f.name == text:
            return f
    return RobotFailure.ABORTED


def detections_msg(found: Sequence[Detection], stamp: Any, base_frame: str,
                   base_from_workplane: RigidTransform) -> DetectionArray:  # fmt: skip
    """The detections (workplane frame) in the robot's base frame, named ``base_frame`` (the
    cell's ``robot.base_frame``): the array and each detection stamped with it."""
    out = DetectionArray(detections=[DetectionMsg(position=Point(*to_frame(base_from_workplane, d.p_workplane)),
                                                  class_id=d.class_id, instance_id=d.instance_id, score=d.score)
                                     for d in found])  # fmt: skip
    out.header.frame_id, out.header.stamp = base_frame, stamp
    for d in out.detections:
        d.header = out.header
    return out


def detections(msg: DetectionArray, stamp: float, workplane_from: WorkplaneFrom) -> list[Detection]:
    """The detections in the workplane frame, each from its own header's frame (the array's
    where a detection's is empty), stamped on the receiver's clock (``stamp``).

    Raises:
        LookupError: a frame nobody can place (the whole message is refused).
    """
    out = []
    for d in msg.detections:
        p = (d.position.x, d.position.y, d.position.z)
        p_workplane = in_workplane(p, d.header.frame_id or msg.header.frame_id, workplane_from)
        out.append(Detection(d.class_id, d.instance_id, p_workplane, float(d.score), stamp))
    return out


def to_frame(target_from_source: RigidTransform, p: Vec3) -> Vec3:
    """``p`` (source frame) in the target frame: the one conversion between the workplane
    frame the cell works in and the base frame on the wire."""
    x, y, z = (float(v) for v in target_from_source.apply(p))
    return x, y, z


def gesture_point(msg: PointStamped, arm: str, stamp: float, workplane_from: WorkplaneFrom,
                  base_from_workplane: RigidTransform) -> GesturePoint:  # fmt: skip
    """A pointer message (in its header's frame; empty: the workplane, the reference's
    convention) as the snap strategies' gesture point, stamped on the receiver's clock.

    Raises:
        LookupError: the point's frame cannot be placed.
    """
    p = in_workplane((float(msg.point.x), float(msg.point.y), float(msg.point.z)), msg.header.frame_id, workplane_from)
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


def rigid_transform(msg: Transform) -> RigidTransform:
    """A ``geometry_msgs/Transform`` (tf's parent_from_child) as ours."""
    t, q = msg.translation, msg.rotation
    return RigidTransform.from_quaternion((t.x, t.y, t.z), (q.x, q.y, q.z, q.w))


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


def robot_state_msg(state: RobotState, stamp: Any) -> RobotStateMsg:
    """What the gripper holds (instance id and class, "" for nothing)."""
    out = RobotStateMsg(holding=state.holding or "", holding_class=state.holding_class or "")
    out.header.stamp = stamp
    return out


def held(msg: RobotStateMsg) -> tuple[str, str | None] | None:
    """``(instance id, class)`` of what a ``robot_state`` message says is held, or None."""
    return (msg.holding, msg.holding_class or None) if msg.holding else None


def question_msg(fields: dict[str, Any], stamp: Any) -> Question:
    """A ``question`` event's fields (text, by, options: answer -> id) as the message."""
    options = dict(fields["options"])
    out = Question(text=str(fields["text"]), kind=str(fields["by"]), answers=[str(a) for a in options],
                   ids=[str(i) for i in options.values()])  # fmt: skip
    out.header.stamp = stamp
    return out


def question(msg: Question) -> tuple[str, dict[str, str]]:
    """``(kind, {answer: id})`` of a question.

    Raises:
        ValueError: its answers and ids do not pair up.
    """
    if len(msg.answers) != len(msg.ids):
        raise ValueError(f"{len(msg.answers)} answers for {len(msg.ids)} ids")
    return msg.kind, dict(zip(msg.answers, msg.ids, strict=True))


def tree_snapshot_msg(shot: Any, stamp: Any) -> TreeSnapshot:
    """A :class:`~app.runtime.decision.TreeSnapshot` as the message: the root's status and the
    deepest running behaviour as fields, the node table as JSON."""
    nodes = list(shot.nodes)  # py_trees' order: each node after its children, the root last
    root = next((n for n in nodes if n["parent"] is None), None)
    running = [n["name"] for n in nodes if n["status"] == "RUNNING"]  # the first: a deepest one
    out = TreeSnapshot(tick=int(shot.tick), status=str(root["status"]) if root else "INVALID",
                       running=running[0] if running else "", text=shot.text, nodes_json=json.dumps(nodes))  # fmt: skip
    out.header.stamp = stamp
    return out


def transcript_msg(text: str, confidence: float | None, stop_word: bool, stamp: Any) -> Transcript:
    out = Transcript(text=text, confidence=-1.0 if confidence is None else float(confidence), stop_word=stop_word)
    out.header.stamp = stamp
    return out


def transcript(msg: Transcript) -> tuple[str, float | None]:
    """``(text, confidence)`` of a transcript (None: none given)."""
    return msg.text, None if msg.confidence < 0 else float(msg.confidence)


def utterance_msg(u: Utterance, stamp: Any) -> UtteranceMsg:
    """What was named in an utterance (a compound's second command stays with the decision node)."""
    out = UtteranceMsg(text=u.text, command=u.command or "", object_class=u.object_class or "", group=u.group or "",
                       area=u.area or "", direction=u.direction or "", answer=u.answer or "")  # fmt: skip
    out.header.stamp = stamp
    return out


def utterance(msg: UtteranceMsg) -> Utterance:
    return Utterance(msg.text, msg.command or None, msg.object_class or None, msg.group or None, msg.area or None,
                     msg.answer or None, direction=msg.direction or None)  # fmt: skip
