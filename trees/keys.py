"""The decision layer's blackboard keys, each named once here. What each one holds is in the
key tables of :mod:`trees.base` (``/inputs/*``, ``/task/*``) and :mod:`trees.snap`
(``/snap/*``), which a test checks against every key the tree's behaviours register."""

from __future__ import annotations

# /inputs/
INPUTS_UTTERANCE = "/inputs/utterance"
INPUTS_DETECTIONS = "/inputs/detections"
INPUTS_OBSTACLES = "/inputs/obstacles"
INPUTS_UNSEEN_BECAUSE = "/inputs/unseen_because"
INPUTS_ROBOT = "/inputs/robot"
INPUTS_GESTURES = "/inputs/gestures"
INPUTS_OPERATOR = "/inputs/operator"

# /task/
TASK_COMMAND = "/task/command"
TASK_GROUP = "/task/group"
TASK_AREA = "/task/area"
TASK_DOUBT = "/task/doubt"
TASK_THEN = "/task/then"
TASK_OBJECT = "/task/object"
TASK_PLACE = "/task/place"
TASK_SPOT = "/task/spot"
TASK_CARRIED = "/task/carried"
TASK_GIVE_HELD = "/task/give_held"
TASK_FAILURE = "/task/failure"
TASK_QUESTION = "/task/question"
TASK_DIRECTION = "/task/direction"
TASK_DECLINED = "/task/declined"
TASK_SELECTING = "/task/selecting"
TASK_NEXT = "/task/next"

# /snap/
SNAP_TARGET = "/snap/target"
SNAP_GROUP = "/snap/group"
SNAP_AREA = "/snap/area"
SNAP_AMONG = "/snap/among"
SNAP_OUTSIDE_AREAS = "/snap/outside_areas"
SNAP_RESULT = "/snap/result"
SNAP_SERVER = "/snap/server"
SNAP_FAILURE = "/snap/failure"


# what gathering the inputs writes each tick
INPUT_KEYS = (INPUTS_UTTERANCE, INPUTS_DETECTIONS, INPUTS_OBSTACLES, INPUTS_UNSEEN_BECAUSE, INPUTS_ROBOT,
              INPUTS_GESTURES, INPUTS_OPERATOR)  # fmt: skip
# what a task starts without (all None) and forgets when it ends
TASK_KEYS = (TASK_COMMAND, TASK_GROUP, TASK_AREA, TASK_DOUBT, TASK_THEN, TASK_OBJECT, TASK_PLACE, TASK_SPOT,
             TASK_CARRIED, TASK_GIVE_HELD, TASK_FAILURE, TASK_QUESTION, TASK_DIRECTION, TASK_DECLINED,
             TASK_SELECTING)  # fmt: skip
# where a selection of each target kind is kept for the task
TASK_SELECTED = {"object": TASK_OBJECT, "place": TASK_PLACE}
