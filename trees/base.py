"""What every behaviour of the decision layer shares: the cell's ports (from ``setup``), its
blackboard client, and the blackboard's keys.

Blackboard keys (named once, as constants, in :mod:`trees.keys`; ``/snap/*`` are described in
:mod:`trees.snap`):

====================  =====================================================================
key                   meaning
====================  =====================================================================
/inputs/utterance     the utterance heard this tick (consumed once), or None
/inputs/detections    the filtered detections, latest
/inputs/obstacles     every object detected, unfiltered (where nothing may be put down)
/inputs/unseen_because  why no detection is kept though objects were detected, or None
/inputs/robot         the robot's :class:`~skills.robot.RobotState`, latest
/inputs/gestures      (person, arm) -> the operator's newest
                      :class:`~modalities.refinery.GesturePoint` (fresh ones)
/inputs/operator      the person track id of the operator, or None when nobody qualifies
/task/command         the command being carried out (pick, place, give, repeat) or None
/task/group           a class or group named with the command, or None
/task/area            an area named with the command, or None
/task/doubt           why the command was heard unsure (to confirm before moving), or None
/task/then            the second command of a compound one (an Utterance), or None
/task/direction       a side said with the command ("the left one"), or None
/task/object          the selected object (:class:`~skills.snap.goal.SnapResult`)
/task/place           the selected place area (:class:`~skills.snap.goal.SnapResult`)
/task/spot            where the held object goes down (workplane frame), and the area id
/task/carried         the class id of the object being carried (for what is said)
/task/give_held       whether a give hands over what is held (decided once per give)
/task/failure         the sentence to say when the task fails, or None
/task/question        the question asked about the target (:class:`~skills.snap.question.Question`)
/task/declined        True once the operator answered a question about the target with "no"
/task/selecting       the target type a selection waits for now (set while it runs), or None
/task/next            a command heard while busy (an Utterance), started when the task ends
====================  =====================================================================
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Access, Status

from trees.errors import TreeSetupError
from trees.keys import INPUT_KEYS, INPUTS_DETECTIONS, INPUTS_GESTURES, TASK_FAILURE, TASK_KEYS, TASK_NEXT
from trees.ports import CellPorts


class CellBehaviour(py_trees.behaviour.Behaviour):
    """A behaviour with the cell's ports (from ``setup(ports=...)``) and blackboard keys.

    Subclasses list the keys they read and write in ``reads`` and ``writes``; ``__init__``
    touches no port, so a tree renders with no robot and no ROS.
    """

    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()

    def __init__(self, name: str) -> None:
        super().__init__(name=name)
        self.ports: CellPorts | None = None
        self.condition_false = False  # the last FAILURE was a condition's "no" (:meth:`no`), not an error
        self.bb = self.attach_blackboard_client(name=name)
        for key in self.reads:
            self.bb.register_key(key=key, access=Access.READ)
        for key in self.writes:
            self.bb.register_key(key=key, access=Access.WRITE)

    def setup(self, **kwargs: Any) -> None:
        ports = kwargs.get("ports")
        if not isinstance(ports, CellPorts):
            raise TreeSetupError(f"{self.name}: setup() needs ports=CellPorts(...), got {type(ports).__name__}")
        self.ports = ports

    def read(self, key: str) -> Any:
        """The value of the blackboard ``key`` (registered in ``reads`` or ``writes``).

        py_trees' attribute access, the check ``Client.get`` ends in: ``get`` first splits
        the name for a nested attribute, which no key of :mod:`trees.keys` has."""
        return getattr(self.bb, key)

    def write(self, key: str, value: Any) -> None:
        """``key`` (registered in ``writes``) set to ``value`` on the blackboard.

        py_trees' attribute access, what ``Client.set`` ends in after checking the same
        access and splitting the name for a nested attribute (no key of :mod:`trees.keys`
        has one): a third of its cost, and the inputs write seven keys every tick."""
        setattr(self.bb, key, value)

    @property
    def p(self) -> CellPorts:
        assert self.ports is not None, f"{self.name}: setup() was not called"
        return self.ports

    def done(self, message: str) -> Status:
        """SUCCESS, saying why in the feedback message."""
        self.feedback_message, self.condition_false = message, False
        return Status.SUCCESS

    def no(self, message: str) -> Status:
        """FAILURE of a condition (nothing to say aloud, nothing went wrong: the answer is no),
        saying why in the feedback message; a viewer draws it neutral (``condition_false``)."""
        self.feedback_message, self.condition_false = message, True
        return Status.FAILURE

    def fail(self, sentence: str) -> Status:
        """FAILURE, with ``sentence`` to be said (``/task/failure``)."""
        self.write(TASK_FAILURE, sentence)
        self.feedback_message, self.condition_false = sentence, False
        return Status.FAILURE


def init_blackboard() -> py_trees.blackboard.Client:
    """Every ``/inputs/`` and ``/task/`` key of the decision layer, set to its empty value."""
    client = py_trees.blackboard.Client(name="init")
    empty: dict[str, Any] = {INPUTS_DETECTIONS: [], INPUTS_GESTURES: {}}
    for key in (*INPUT_KEYS, TASK_NEXT, *TASK_KEYS):
        client.register_key(key=key, access=Access.WRITE)
        client.set(key, empty.get(key))
    return client
