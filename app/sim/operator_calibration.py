"""The pointing calibration dialogue (:mod:`app.runtime.operator_calibration`) done with a
simulated operator on simulated time."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from app.cell import CellConfig
from app.runtime.operator_calibration import CalibrationDialogue
from app.sim.cell import Point, SimulatedCell, SimulatedOperator
from app.sim.operator import PointingError
from modalities.workplane import Workplane
from skills.clock import Clock, ManualClock
from skills.events import Event, EventLog
from skills.speaker import ConsoleVoice, Speaker, Voice

FPS = 30.0  # the simulated camera
TICK_HZ = 10.0  # the dialogue's steps
REACT_S = 0.5  # the simulated operator points this long after the prompt ...
HOLD_S = {True: 2.5, False: 1.2}  # ... for this long (careful, quick)


def simulated(cell: CellConfig, errors: Mapping[str, PointingError], seed: int, *, workplane: Workplane | None = None,
              voice: Callable[[Clock], Voice] = ConsoleVoice,
              progress: Callable[[CalibrationDialogue, float], None] | None = None) -> CalibrationDialogue:  # fmt: skip
    """The dialogue done with the simulated operator on simulated time: asked, they point
    with that arm where the prompt says, with that arm's pointing error (``errors``: arm ->
    error; careful gestures with its held pointing), through the simulated camera and the one
    perception pipeline (on ``workplane``, what perception believes the board is; default:
    the board's true corners); ``voice`` makes the voice on the dialogue's clock; ``progress``
    sees the dialogue each time it asks for a gesture."""
    hands = list(errors)
    clock = ManualClock()
    events = EventLog(clock)
    rng = np.random.default_rng(seed)
    people = {hand: SimulatedOperator(cell, hand, error, [], rng) for hand, error in errors.items()}
    sim = SimulatedCell(cell, clock, events, people[hands[0]], rng=rng, workplane=workplane)
    speaker = Speaker(voice(clock), events)
    dialogue = CalibrationDialogue(sim.inputs, speaker, clock, events, hands)

    def react(event: Event) -> None:  # the simulated operator does as asked
        asked = event.fields.get("asked") if event.kind == "calibration" else None
        if asked is not None and dialogue.current is not None:
            person = people[asked["arm"]]
            sim.operator, sim.people = person, (person,)
            hold = HOLD_S[asked["careful"]]
            person.script.append(Point(event.t + REACT_S, dialogue.current.at, hold, careful=asked["careful"]))
            if progress is not None:
                progress(dialogue, event.t)

    events.listeners.append(react)
    frames_per_tick = round(FPS / TICK_HZ)
    frame = 0
    while True:
        sim.step()
        if frame % frames_per_tick == 0 and dialogue.step():
            return dialogue
        speaker.poll()
        frame += 1
        clock.advance(1 / FPS)
