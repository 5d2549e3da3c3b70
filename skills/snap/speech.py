"""Speech strategies: an object class or a place area named by the operator."""

from __future__ import annotations

from modalities.speech import Utterance
from skills.snap.goal import SnapFailure, SnapFeedback, SnapGoal, SnapResult, TargetType
from skills.snap.strategy import SnapStrategy


class SpeechStrategy(SnapStrategy):
    """A strategy that listens to what is said from the goal's start on."""

    listening = "Listening."

    def reset(self, goal: SnapGoal, now: float) -> None:
        self.goal = goal
        self._since = now
        self.feedback = SnapFeedback(self.listening)

    def heard(self) -> list[Utterance]:
        """What was said since the goal started, oldest first."""
        return [u for _, u in self.context.inputs.utterances.since(self._since)]


class SpeechToObject(SpeechStrategy):
    """The class named with the command (the goal's group) or said during the goal.

    Exactly one detection of it: that object (confidence 1). Several: an ``is_group`` result
    for the class, so that the caller lets the gesture decide among them. None: a failure.
    """

    name = "speech_object"
    listening = "Listening for an object name."

    def step(self, now: float) -> SnapResult | SnapFailure | None:
        assert self.goal is not None, "step() before reset()"
        ctx = self.context
        group = self.goal.group
        for utterance in self.heard():
            group = utterance.object_class or utterance.group or group
        if group is None:
            return None
        wanted = ctx.classes_of(group)
        found = [d for d in ctx.inputs.detections(now) if d.class_id in wanted]
        if not found:
            return SnapFailure(f"I see no {ctx.spoken(group)}")
        if len(found) == 1:
            d = found[0]
            return SnapResult(d.instance_id, TargetType.OBJECT, d.class_id, d.p_workplane, False, 1.0, self.name)
        n = len(found)
        x, y, z = (sum(d.p_workplane[i] for d in found) / n for i in range(3))
        return SnapResult(group, TargetType.OBJECT, group, (x, y, z), True, 1.0 / n, self.name)


class SpeechToArea(SpeechStrategy):
    """The place area named with the command (the goal's area) or said during the goal."""

    name = "speech_area"
    listening = "Listening for an area name."

    def step(self, now: float) -> SnapResult | SnapFailure | None:
        assert self.goal is not None, "step() before reset()"
        ctx = self.context
        area_id = self.goal.area
        for utterance in self.heard():
            area_id = utterance.area or area_id
        if area_id is None:
            return None
        area = ctx.areas.get(area_id)
        if area is None:
            return SnapFailure(f"there is no {area_id.replace('_', ' ')} here")
        p_workplane = (area.center[0], area.center[1], 0.0)
        return SnapResult(area.id, TargetType.AREA, None, p_workplane, False, 1.0, self.name)
