"""Gesture strategies: the operator's held gesture snapped to a detected object or a place
area.

Two rules (``snap.rule``): ``nearest``, the paper's (the mean of N stable gesture samples,
the nearest object, or the area containing it), and ``posterior`` (the default): a posterior
over the candidates (:mod:`skills.snap.posterior`) under the operator's spread for that arm,
selecting as soon as one candidate reaches ``snap.threshold`` (from ``snap.min_samples``
samples on), and, when ``samples`` stable samples still leave two candidates close, an
``unsure`` answer naming them: the cell asks which one is meant; the robot does not move.
"""

from __future__ import annotations

import math

from modalities.detection import Detection
from skills.snap.goal import SnapFailure, SnapGoal, SnapResult, TargetType
from skills.snap.posterior import Belief, Candidate, describe, posterior
from skills.snap.question import could_be_meant
from skills.snap.strategy import GestureWindow, SnapContext, SnapStrategy, StableGesture

STILL_M = 0.015  # the posterior rule: a window's halves' means this close (the arm is held)
REMEMBER_S = 5.0  # an object seen during a selection stays an alternative this long after
PAUSE_S = 0.4  # a follow-up takes a new gesture: the operator's points must pause this long first


class GestureStrategy(SnapStrategy):
    """A strategy that waits for a stable window of gesture samples (the paper's test)."""

    def __init__(self, context: SnapContext) -> None:
        super().__init__(context)
        self.window = GestureWindow(context.params)

    def reset(self, goal: SnapGoal, now: float) -> None:
        self.goal = goal
        self.window.reset(now)
        self.feedback = self.window.feedback()
        self._await_pause = goal.among is not None

    def stable(self, now: float) -> StableGesture | None:
        """The stable window once there is one (``min_samples`` points by the posterior
        rule, ``samples`` by the paper's); until then the feedback says how it goes. A
        follow-up (``among``) takes only a new gesture: points that go on from the one asked
        about are skipped until the operator's arm has paused for ``PAUSE_S``."""
        p = self.context.params
        if self._await_pause:
            latest = max((g.stamp for g in self.context.inputs.latest_gestures()), default=None)
            if latest is not None and now - latest < PAUSE_S:
                self.window.reset(now)  # still the gesture asked about
                self.feedback = self.window.feedback("Answer, or lower your arm and point again.")
                return None
            self._await_pause = False
        if p.rule == "posterior":
            stable = self.window.update(self.context.inputs, p.min_samples, STILL_M)
        else:
            stable = self.window.update(self.context.inputs)
        if stable is None:
            self.feedback = self.window.feedback()
        return stable

    def among(self, ids: list[str]) -> list[str]:
        """``ids`` narrowed to the goal's ``among`` (a follow-up to a question)."""
        assert self.goal is not None
        return ids if self.goal.among is None else [i for i in ids if i in self.goal.among]

    def decide(self, stable: StableGesture, candidates: list[Candidate], what: str) -> tuple[
            Belief, tuple[Belief, ...], bool, str] | None:  # fmt: skip
        """The posterior rule: (the most probable, the posterior, unsure?, why), or None to
        keep watching (the feedback says why)."""
        ctx, p = self.context, self.context.params
        n = len(stable.samples)
        beliefs, nothing = posterior(candidates, ctx.corrected(stable.arm, stable.mean),
                                     ctx.pointing(stable.arm).sd_m(n), board_area_m2=ctx.board_area_m2)  # fmt: skip
        why = f"{stable.arm} arm, {n} samples: {describe(beliefs, nothing)}"
        best = beliefs[0]
        if best.p >= p.threshold:
            return best, beliefs, False, why
        if n < p.samples:
            self.feedback = self.window.feedback(f"Hold still: {describe(beliefs, nothing, 2)} so far.")
            return None
        if nothing >= best.p:
            self.feedback = self.window.feedback(f"You point at no {what}.")
            return None
        if self.goal is not None and self.goal.among is not None:  # a follow-up answers only when sure
            self.feedback = self.window.feedback(f"Still unsure: {describe(beliefs, nothing, 2)}.")
            return None
        return best, could_be_meant(beliefs), True, why  # a question offers only what could be meant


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
        candidates = ctx.inputs.detections(now)
        group = self.goal.group
        if group is not None:
            wanted = ctx.classes_of(group)
            candidates = [d for d in candidates if d.class_id in wanted]
        if self.goal.outside_areas:  # a pick first, for a place: what lies in an area is not it
            areas = list(ctx.areas.values())
            candidates = [d for d in candidates if not any(a.contains(d.p_workplane[:2]) for a in areas)]
        self._seen.update({d.instance_id: d for d in candidates})  # every step: the posterior's memory
        stable = self.stable(now)
        if stable is None:
            return None
        if not candidates:
            where = " outside the place areas" if self.goal.outside_areas else ""
            return SnapFailure(f"I see no {ctx.spoken(group) if group else 'objects'}{where}")
        if ctx.params.rule == "posterior":
            return self._by_posterior(now, stable, candidates)
        ranked = sorted((math.dist(d.p_workplane[:2], stable.mean), i) for i, d in enumerate(candidates))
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
            det.p_workplane,
            False,
            max(0.0, min(1.0, confidence)),
            self.name,
            stable.samples,
        )

    def reset(self, goal: SnapGoal, now: float) -> None:
        super().reset(goal, now)
        self._seen: dict[str, Detection] = {}

    def _by_posterior(
        self, now: float, stable: StableGesture, detections: list[Detection]
    ) -> SnapResult | SnapFailure | None:
        """Every candidate seen since the goal began stays an alternative (an object whose
        detection drops out for a while must not make its neighbour look sure), but only one
        seen now is selected; a follow-up waits until both objects asked about are seen."""
        present = {d.instance_id: d for d in detections}
        seen = {i: d for i, d in self._seen.items() if now - d.stamp <= REMEMBER_S}
        ids = self.among(list(seen))
        assert self.goal is not None
        missing = [i for i in self.goal.among or () if i not in present]
        if not ids or missing:
            self.feedback = self.window.feedback(
                f"Waiting to see the {' and the '.join(missing) or 'objects asked about'}."
            )
            return None
        candidates = []
        for i in ids:
            x, y, _ = seen[i].p_workplane
            candidates.append(Candidate(i, (x, y), seen[i].score, class_id=seen[i].class_id))
        decided = self.decide(stable, candidates, "object")
        if decided is None:
            return None
        best, beliefs, unsure, why = decided
        det = present.get(best.id)
        if det is None:
            self.feedback = self.window.feedback(f"The {best.id} is not seen now.")
            return None
        if det.merged and not unsure:  # several objects the detector could not tell apart
            return SnapFailure(
                f"the objects there are too close together to tell apart ({', '.join((det.instance_id, *det.merged))})"
            )
        return SnapResult(det.instance_id, TargetType.OBJECT, det.class_id, det.p_workplane, False, best.p, self.name,
                          stable.samples, posterior=beliefs, unsure=unsure, reason=f"gesture, {why}", arm=stable.arm,
                          gestured=stable.mean)  # fmt: skip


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
        stable = self.stable(now)
        if stable is None:
            return None
        if ctx.params.rule == "posterior":
            return self._by_posterior(stable)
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
            p_workplane,
            False,
            confidence,
            self.name,
            stable.samples,
            fallback=not inside,
        )

    def _by_posterior(self, stable: StableGesture) -> SnapResult | None:
        ctx = self.context
        ids = self.among(list(ctx.areas))
        if not ids:
            self.feedback = self.window.feedback("None of the areas asked about is known.")
            return None
        candidates = [Candidate(i, ctx.areas[i].center, size=ctx.areas[i].size) for i in ids]
        decided = self.decide(stable, candidates, "area")
        if decided is None:
            return None
        best, beliefs, unsure, why = decided
        area = ctx.areas[best.id]
        p_workplane = (area.center[0], area.center[1], 0.0)
        return SnapResult(area.id, TargetType.AREA, None, p_workplane, False, best.p,
                          self.name, stable.samples, fallback=not area.contains(stable.mean), posterior=beliefs,
                          unsure=unsure, reason=f"gesture, {why}")  # fmt: skip
