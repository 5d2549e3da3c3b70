"""Gesture strategies (the paper's): the mean of N stable gesture samples, snapped to the
nearest detected object or to the place area containing it."""

from __future__ import annotations

import math

from skills.snap.goal import SnapFailure, SnapGoal, SnapResult, TargetType
from skills.snap.strategy import GestureWindow, SnapContext, SnapStrategy, StableGesture


class GestureStrategy(SnapStrategy):
    """A strategy that waits for a stable window of gesture samples (the paper's test)."""

    def __init__(self, context: SnapContext) -> None:
        super().__init__(context)
        self.window = GestureWindow(context.params)

    def reset(self, goal: SnapGoal, now: float) -> None:
        self.goal = goal
        self.window.reset(now)
        self.feedback = self.window.feedback()

    def stable(self) -> StableGesture | None:
        """The stable window once there is one; until then the feedback says how it goes."""
        stable = self.window.update(self.context.inputs)
        if stable is None:
            self.feedback = self.window.feedback()
        return stable


class GestureToObject(GestureStrategy):
    """The detected object nearest (in the board plane) to the stable gesture mean.

    The goal's group limits the candidates. With no candidate at all it fails at once ("I see
    no big bolt"); with none within ``max_object_distance`` it keeps watching the gesture.

    Confidence: ``(1 - d1 / max_distance) * (1 - d1 / d2)``, where d1 and d2 are the distances
    to the nearest and second nearest candidates: near and unambiguous is close to 1.
    """

    name = "gesture_object"

    def step(self, now: float) -> SnapResult | SnapFailure | None:
        assert self.goal is not None, "step() before reset()"
        ctx = self.context
        stable = self.stable()
        if stable is None:
            return None
        candidates = ctx.inputs.detections(now)
        group = self.goal.group
        if group is not None:
            wanted = ctx.classes_of(group)
            candidates = [d for d in candidates if d.class_id in wanted]
        if not candidates:
            return SnapFailure(f"I see no {ctx.spoken(group)}" if group else "I see no objects")
        ranked = sorted((math.dist(ctx.to_workplane(d.p_base)[:2], stable.mean), i) for i, d in enumerate(candidates))
        d1, nearest = ranked[0]
        max_d = ctx.params.max_object_distance_m
        if d1 > max_d:
            self.feedback = self.window.feedback(f"No object within {max_d * 100:.0f} cm of where you point.")
            return None
        d2 = ranked[1][0] if len(ranked) > 1 else math.inf
        confidence = (1 - d1 / max_d) * (1 - d1 / d2 if d2 > 0 else 0.0)
        det = candidates[nearest]
        return SnapResult(
            det.instance_id,
            TargetType.OBJECT,
            det.class_id,
            det.p_base,
            ctx.to_workplane(det.p_base),
            False,
            max(0.0, min(1.0, confidence)),
            self.name,
            stable.samples,
        )


class GestureToArea(GestureStrategy):
    """The place area containing the stable gesture mean; when it is outside every area, the
    area whose centre is nearest (``fallback`` set, confidence halved).

    Confidence inside an area: ``1 - 0.5 * r``, r the mean's distance from the centre relative
    to the half-diagonal; as a fallback: ``0.5 * half-diagonal / (half-diagonal + distance)``.
    """

    name = "gesture_area"

    def step(self, now: float) -> SnapResult | SnapFailure | None:
        ctx = self.context
        if not ctx.areas:
            return SnapFailure("there are no place areas")
        stable = self.stable()
        if stable is None:
            return None
        inside = [a for a in ctx.areas.values() if a.contains(stable.mean)]
        by_distance = sorted(inside or ctx.areas.values(), key=lambda a: math.dist(a.center, stable.mean))
        area = by_distance[0]
        distance = math.dist(area.center, stable.mean)
        half_diagonal = math.hypot(*area.size) / 2
        if inside:
            confidence = 1 - 0.5 * min(1.0, distance / half_diagonal)
        else:
            confidence = 0.5 * half_diagonal / (half_diagonal + distance)
        p_workplane = (area.center[0], area.center[1], 0.0)
        return SnapResult(
            area.id,
            TargetType.AREA,
            None,
            ctx.to_base(p_workplane),
            p_workplane,
            False,
            confidence,
            self.name,
            stable.samples,
            fallback=not inside,
        )
