"""The cell's frames on the wire: what a stamped input means in the workplane frame.

The cell knows three frames by itself: the workplane, the robot's base (``robot.base_frame``,
placed by the cell file's ``robot.workplane_in_base``) and, where a calibration is loaded, the
camera (``camera.frame``). A point stamped in any of them is converted with the cell's own
transforms (no wait for tf); one stamped in another frame goes through tf (``/tf``,
``/tf_static``), and one whose frame tf does not know is refused, with the reason, never used
as if it were in the workplane frame. An empty ``frame_id`` is the reference's convention for
its pointer topics: the workplane frame.
"""

from __future__ import annotations

from typing import Any

from app.ros.convert import WORKPLANE_FRAME, rigid_transform
from modalities.cell import RobotMount
from modalities.geometry.transform import RigidTransform

LOOKUP_TIMEOUT_S = 0.05  # a callback waits no longer for tf: the input is refused instead


class UnknownFrameError(LookupError):
    """An input stamped in a frame that neither the cell nor tf can place."""


class CellFrames:
    """``workplane_from(frame)`` for the cell's frames, and through ``tf`` (a ``tf2_ros.Buffer``
    with its listener; None: the cell's own frames only) for the others."""

    def __init__(self, base_frame: str, base_from_workplane: RigidTransform,
                 camera: tuple[str, RigidTransform] | None = None, tf: Any = None) -> None:  # fmt: skip
        self.base_frame, self.base_from_workplane = base_frame, base_from_workplane
        self.known = {WORKPLANE_FRAME: RigidTransform.identity(), "": RigidTransform.identity(),
                      base_frame: base_from_workplane.inverse()}  # fmt: skip
        if camera is not None:
            frame, camera_from_workplane = camera
            self.known[frame] = camera_from_workplane.inverse()
        self.tf = tf

    @staticmethod
    def of(robot: RobotMount, tf: bool = True) -> CellFrames:
        """The frames of a cell file's ``robot`` section, and tf's for the others when ``tf``
        (a listener on ``/tf`` and ``/tf_static``, in a node)."""
        buffer = None
        if tf:
            import tf2_ros

            buffer = tf2_ros.Buffer()
            buffer.listener = tf2_ros.TransformListener(buffer)  # kept: it listens while it lives
        return CellFrames(robot.base_frame, robot.base_from_workplane, tf=buffer)

    def workplane_from(self, frame: str) -> RigidTransform:
        """The transform taking points stamped ``frame`` into the workplane frame (tf's latest).

        Raises:
            UnknownFrameError: neither the cell nor tf knows ``frame`` (the message says which).
        """
        if frame in self.known:
            return self.known[frame]
        if self.tf is None:
            ours = ", ".join(sorted(set(self.known) - {""}))
            raise UnknownFrameError(f"frame {frame!r} is not one of the cell's ({ours})")
        import rospy

        try:
            msg = self.tf.lookup_transform(WORKPLANE_FRAME, frame, rospy.Time(0), rospy.Duration(LOOKUP_TIMEOUT_S))
        except Exception as e:  # tf2's LookupException, ConnectivityException, ExtrapolationException
            raise UnknownFrameError(f"no transform from {frame!r} to {WORKPLANE_FRAME!r} ({type(e).__name__}: "
                                    f"{str(e).strip()[:160]})") from e  # fmt: skip
        return rigid_transform(msg.transform)
