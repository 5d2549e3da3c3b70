"""The gesturing node (``python -m app ros gesture --workplane W.yaml [--poses]``).

Inputs: the RealSense topics of the reference (colour, aligned depth and its camera_info); with
``--poses`` the 2-D poses come from OpenDR's pose topic (``opendr/poses``) instead of the
node's own BlazePose. With ``--camera realsense|folder:DIR`` the node reads the camera itself
(Debian has no RealSense ROS driver) and publishes those topics for the others.

Frames go through the one perception pipeline whole: pose, refinery, operator policy, and on
every ``perception.detect_every``-th colour frame the cell's object detector
(``perception.objects``) and the localiser, from the same frames. Outputs (names relative:
:mod:`app.ros.topics`): the operator's gesture points on the reference's
``gesture_pointer/{left,right}_pointer`` (PointStamped, workplane frame), every tracked person's
on ``gesture_pointer/people`` (``PersonPointerArray``, the operator marked), each detector run's
objects on ``detections`` (``DetectionArray``, the robot's base frame, named by
``robot.base_frame``; an empty list when it saw nothing), RViz sphere markers
``gesture_pointer/{left,right}_marker``, the projection image ``gesture_projection`` (rgb8, in
the camera frame), and on ``/tf_static`` the base -> workplane transform (the cell file's
``robot.workplane_in_base``, the base named ``robot.base_frame``) and the workplane -> camera
one (the calibrated workplane, the camera named by the cell file's ``camera.frame``): one tree,
so that RViz places pointers, detections and goals in one picture.

The camera frame has one name, the cell file's ``camera.frame``: a workplane calibrated in
another frame is refused at start, and a camera whose images name another frame is said once
in the log (its images are published under the cell's name when this node reads the camera).
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PointStamped
from pointing_cell_msgs.msg import DetectionArray, OpenDRPose2D, PersonPointerArray
from sensor_msgs.msg import CameraInfo, Image
from visualization_msgs.msg import Marker

from app.cell import CellConfig
from app.errors import InputError
from app.ros.convert import (
    WORKPLANE_FRAME,
    detections_msg,
    image_array,
    image_msg,
    intrinsics,
    opendr_pose,
    people_msg,
    point_stamped,
    transform_stamped,
)
from app.ros.master import NativeWork, init_node, quiet_on_shutdown, subscribe
from app.ros.topics import COLOR, DEPTH, DETECTIONS, INFO, MARKERS, PEOPLE, POINTERS, POSES, PROJECTION
from app.runtime.annotation import draw_projection
from app.runtime.assembly import assemble_front
from app.runtime.scene_watch import SceneWatch
from modalities.detection import Detection
from modalities.detectors.localisation import ObjectLocaliser
from modalities.geometry.depth import DepthImage
from modalities.keypoints import Pose2D
from modalities.workplane import Workplane
from skills.events import EventLog
from skills.perception import PerceptionFrame, PerceptionPipeline

POSE_BATCH_S = 0.05  # OpenDR's messages of one frame arrive within this
CLOSE_S = 8.0  # how long the node waits, as it ends, for the frame in the models


def marker(point: PointStamped, arm: str) -> Marker:
    m = Marker(type=Marker.SPHERE, action=Marker.ADD, ns="gesture_pointer", id=0 if arm == "left" else 1)
    m.header = point.header
    m.pose.position = point.point
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = m.scale.z = 0.03
    m.color.a, m.color.r, m.color.b = 1.0, 1.0 if arm == "right" else 0.2, 1.0 if arm == "left" else 0.2
    m.lifetime = rospy.Duration(0.5)
    return m


class GesturingNode:
    def __init__(self, cell: CellConfig, workplane: Workplane, use_pose_topic: bool, depth_scale_m: float) -> None:
        self.cell, self.workplane, self.depth_scale_m = cell, workplane, depth_scale_m
        self.pipeline: PerceptionPipeline | None = None
        self.intrinsics: Any = None
        self.depth: DepthImage | None = None
        self.lock = threading.Lock()
        self.native = NativeWork()  # a frame in the models: not under way when the node exits
        self.batch_lock = threading.Lock()
        self._batch: Any = ()  # (stamp, poses, first arrival) of the frame being gathered
        self.pointers = {arm: rospy.Publisher(topic, PointStamped, queue_size=10) for arm, topic in POINTERS.items()}
        self.markers = {arm: rospy.Publisher(topic, Marker, queue_size=10) for arm, topic in MARKERS.items()}
        self.people = rospy.Publisher(PEOPLE, PersonPointerArray, queue_size=10)
        self.projection = rospy.Publisher(PROJECTION, Image, queue_size=2)
        self.detections = rospy.Publisher(DETECTIONS, DetectionArray, queue_size=5)
        self.tf = tf2_ros.StaticTransformBroadcaster()
        self.events = EventLog(rospy.get_time)  # what the camera stopped showing, said once on the node's log
        self.events.listeners.append(lambda e: rospy.logwarn(e.fields["text"]) if e.kind == "notice" else None)
        self.watch = SceneWatch.for_cell(cell, self.events, watch_objects=False)
        from modalities.perception import build_detector, build_pose

        self.estimator = None if use_pose_topic else build_pose(cell.perception.pose)
        self.detector = build_detector(cell.perception.objects)
        subscribe(INFO, CameraInfo, self.on_info, queue_size=1)
        subscribe(DEPTH, Image, self.on_depth, queue_size=1)
        if use_pose_topic:
            subscribe(POSES, OpenDRPose2D, self.on_pose, queue_size=10)
            self.timer = rospy.Timer(rospy.Duration(POSE_BATCH_S / 2), self.flush_poses)
        if not use_pose_topic or self.detector is not None:  # the colour frames: poses, objects or both
            subscribe(COLOR, Image, self.on_color, queue_size=1, buff_size=2**24)

    def on_info(self, msg: CameraInfo) -> None:
        if self.pipeline is not None:
            return
        self.intrinsics = intrinsics(msg)
        localiser = ObjectLocaliser(self.intrinsics, self.workplane.camera_from_workplane.inverse())
        front = assemble_front(self.cell, rospy.get_time, self.events, workplane=self.workplane,
                               intrinsics=self.intrinsics, pose=self.estimator, detector=self.detector,
                               localiser=localiser, detect_every=self.cell.perception.detect_every)  # fmt: skip
        self.pipeline = front.perception
        camera, robot, now = self.cell.camera.frame, self.cell.robot, rospy.Time.now()
        if msg.header.frame_id and msg.header.frame_id != camera:
            rospy.logwarn(f"{INFO}: the camera names its frame {msg.header.frame_id!r}, the cell file's camera.frame "
                          f"is {camera!r}: tf places the camera under the cell's name")  # fmt: skip
        self.tf.sendTransform(
            [  # one tree: base -> workplane (the cell file's mount) -> camera (the calibration)
                transform_stamped(robot.base_from_workplane, robot.base_frame, WORKPLANE_FRAME, now),
                transform_stamped(self.workplane.camera_from_workplane.inverse(), WORKPLANE_FRAME, camera, now),
            ]
        )

    def on_depth(self, msg: Image) -> None:
        with self.lock:
            self.depth = DepthImage(image_array(msg), self.depth_scale_m)

    def on_pose(self, msg: OpenDRPose2D) -> None:
        """OpenDR sends one message per person: the poses of one image (one stamp) are
        gathered and refined together, so that the operator policy sees everyone in the frame;
        a frame is processed when the next one starts, or by :meth:`flush_poses` after
        ``POSE_BATCH_S``."""
        with self.batch_lock:
            if self._batch and self._batch[0] != msg.header.stamp:
                self._flush()
            if not self._batch:
                self._batch = (msg.header.stamp, [], rospy.get_time())
            self._batch[1].append(opendr_pose(msg))

    def flush_poses(self, _event: Any = None) -> None:
        """A frame whose people all arrived (none for ``POSE_BATCH_S``) is processed."""
        with self.batch_lock:
            if self._batch and rospy.get_time() - self._batch[2] >= POSE_BATCH_S:
                self._flush()

    def _flush(self) -> None:
        stamp, poses, _ = self._batch
        self._batch = ()
        self.process(stamp, poses, None)

    def on_color(self, msg: Image) -> None:
        """A colour frame: the whole pipeline with the node's own estimator (the detector on
        its schedule), or, poses coming from OpenDR, the detector alone."""
        with self.lock:
            depth, pipeline = self.depth, self.pipeline
        if depth is None or pipeline is None:
            return
        rgb, stamp = image_array(msg), msg.header.stamp
        with self.native.work() as go:
            if not go:
                return
            if self.estimator is None:
                self.publish_detections(pipeline.detect(stamp.to_sec(), rgb, depth), stamp)
                return
            frame = pipeline.frame(stamp.to_sec(), rgb, depth)
        self.publish_detections(None if frame.detections is None else list(frame.detections), stamp)
        self.publish(frame, stamp, rgb)

    def publish_detections(self, found: list[Detection] | None, stamp: Any) -> None:
        if found is not None:  # a detector run (an empty list: it saw nothing, which the snap inputs count)
            robot = self.cell.robot
            self.detections.publish(detections_msg(found, stamp, robot.base_frame, robot.base_from_workplane))

    def process(self, stamp: Any, poses: list[Pose2D], rgb: np.ndarray | None) -> None:
        """OpenDR's poses of one frame."""
        with self.lock:
            depth, pipeline = self.depth, self.pipeline
        if depth is None or pipeline is None:
            return
        self.publish(pipeline.poses(stamp.to_sec(), poses, depth), stamp, rgb)

    def publish(self, frame: PerceptionFrame, stamp: Any, rgb: np.ndarray | None) -> None:
        self.watch.frame(frame, rgb)
        operator = frame.operator_frame
        for arm, point in (operator.points if operator is not None else {}).items():  # the reference's topics
            msg = point_stamped(point.p_workplane, WORKPLANE_FRAME, stamp)
            self.pointers[arm].publish(msg)
            self.markers[arm].publish(marker(msg, arm))
        everyone = [p for person in frame.people for p in person.points.values()]
        if everyone:
            self.people.publish(people_msg(everyone, frame.operator, stamp))
        if rgb is not None and self.projection.get_num_connections():
            drawn = draw_projection(np.ascontiguousarray(rgb[:, :, ::-1]), self.workplane, self.intrinsics,
                                    list(frame.people), everyone, operator=frame.operator)  # fmt: skip
            self.projection.publish(image_msg(np.ascontiguousarray(drawn[:, :, ::-1]), "rgb8", self.cell.camera.frame,
                                              stamp))  # fmt: skip


def publish_camera(spec: str, frame: str, loop: bool = False) -> None:
    """Read the camera ``spec`` names and publish its frames on the reference's topics, named
    ``frame`` (the cell's camera frame; a thread of its own; the recording's end, or a camera
    error, ends it; ``loop``: a recorded folder plays over and over)."""
    from app.ros.convert import camera_info
    from app.runtime.cameras import open_camera

    camera = open_camera(spec, paced=True, loop=loop)
    color = rospy.Publisher(COLOR, Image, queue_size=2)
    depth = rospy.Publisher(DEPTH, Image, queue_size=2)
    info = rospy.Publisher(INFO, CameraInfo, queue_size=2, latch=True)

    def play() -> None:
        with quiet_on_shutdown():
            frames()

    def frames() -> None:
        while not rospy.is_shutdown():
            got = camera.read()
            if got is None:
                rospy.loginfo("the camera has no more frames")
                return
            now = rospy.Time.now()
            info.publish(camera_info(camera.intrinsics, frame, now))
            depth.publish(image_msg(np.asarray(got.depth.data, dtype=np.uint16), "16UC1", frame, now))
            color.publish(image_msg(got.color_rgb, "rgb8", frame, now))

    threading.Thread(target=play, name="camera", daemon=True).start()


def run(cell: CellConfig, workplane_path: str, use_pose_topic: bool, camera: str | None = None,
        depth_scale_m: float = 0.001, loop: bool = False) -> None:  # fmt: skip
    workplane = Workplane.load(workplane_path)
    if workplane.camera_frame != cell.camera.frame:
        raise InputError(f"{workplane_path}: camera_frame: calibrated in {workplane.camera_frame!r}, but the cell "
                         f"file's camera.frame is {cell.camera.frame!r} (one camera, one name: calibrate again, or "
                         "set camera.frame)")  # fmt: skip
    init_node("gesture_pointer")
    node = GesturingNode(cell, workplane, use_pose_topic, depth_scale_m)
    if camera:
        publish_camera(camera, cell.camera.frame, loop)
    rospy.loginfo("gesturing node up")
    rospy.spin()
    node.native.close(CLOSE_S)
