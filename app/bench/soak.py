"""`python -m app bench soak --sessions N --seed S [--json]`: random but valid sessions on the
simulated cell, with the cell's safety invariants checked on every tick.

Session ``i`` of seed ``S`` is drawn from ``numpy.random.default_rng([S, i])`` (so
``--start i --sessions 1`` reruns it alone): the objects on the board (graspable classes and
targets that are not), commands with and without a class, group or area named and in several
phrasings, chit-chat, empty, huge and non-ASCII transcripts, yes, no and repeat, stops at
random moments, pointing at objects, areas and off the board (sometimes while speaking), the
operator's pointing error, bystanders who point, the detector's noise, misses, ghosts and
misclassifications, grasp failures.

The monitor knows what each transcript meant (the generator labels it; the cell's parser is
not asked), and watches what the robot is sent, what is said and what is spoken:

========================  ===========================================================
invariant                 violated when
========================  ===========================================================
exception                 a tick raised
stop_late                 after the first tick that follows a heard stop, a skill
                          started before the stop still runs
motion_without_command    a skill starts with no command heard since the last stop
                          that it could serve (chit-chat, a stop, nothing)
wrong_class               a pick or give goes to an object (as it lies on the board) of
                          another class than every command it could serve named
not_graspable             the robot is sent to grasp a class it cannot grasp
place_outside             a place outside the area it is for, or a put-down away from
                          the cell's default spot
place_not_free            a place onto an object that lies there
said_wrong_object         "Picked the X." said while the gripper holds no X
unanswered                a transcript with words in it (a letter or digit, of any script)
                          gets no spoken answer
speech_late               a line spoken more than ``LATE_SPEECH_S`` after it was said
not_idle                  a minute after everybody's last action, the robot still moves,
                          a task runs or an utterance waits (a session ends as soon as the
                          cell is idle after its last action: nothing can happen after that)
memory_growth             the long session's live objects or allocated blocks grow by
                          more than ``MEMORY_GROWTH`` from the end of its first third to
                          its end (the medians of three counts at each)
========================  ===========================================================
"""

from __future__ import annotations

import dataclasses
import gc
import math
import re
import statistics
import sys
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import py_trees

from app.cell import CellConfig, WorldObject
from app.runtime.decision import still_going
from app.sim.cell import Point, Say
from app.sim.detector import DetectorErrors
from app.sim.operator import PointingError
from app.sim.robot import Faults
from app.sim.scenario import Bystander, Scenario, session_for
from app.sim.session import SimulatedSession
from skills.speaker import ConsoleVoice
from trees.selection import DEFAULT_SPOT_M

INVARIANTS = (
    "exception", "stop_late", "motion_without_command", "wrong_class", "not_graspable", "place_outside",
    "place_not_free", "said_wrong_object", "unanswered", "speech_late", "not_idle", "memory_growth",
)  # fmt: skip
LATE_SPEECH_S = 10.0
LIES_THERE_M = 0.03  # what lies this close to where a skill was sent is what it acts on (the judge's view)
SETTLE_S = 60.0  # simulated time after the last action: a snap timeout, a queued task, a give
MEMORY_GROWTH = 0.02  # of the live objects, between the long session's first and last thirds
SAMPLES = 12  # counts of the live objects over the long session (three around each end compared)
EXAMPLES = 20  # violations kept with their session, time and details

CHATTER = (
    "nice weather today", "where is my coffee", "the meeting starts at three", "did you see the game yesterday",
    "I think the printer is broken again", "how was your weekend", "lunch is ready", "hello there",
    # with the cell's command words in them: never a command (the speech issue's worst finding)
    "could you take a break", "I will hand in the report tomorrow", "did you pick a restaurant", "put on some music",
    "give him a call later", "I dropped my pen", "don't pick that up", "take it easy", "can you bring the car round",
)  # fmt: skip
NON_ASCII = ("¿dónde está el café?", "機械はどこ", "ça va très bien, merci", "größer ist besser", "🙂🙂")
STOPS = ("stop", "halt", "stop it", "no no stop", "cancel that", "abort now", "stop stop stop")
ANSWERS = ("yes", "no", "yeah", "nope")
REPEATS = ("repeat", "say again", "pardon")
PHRASINGS = {
    "pick": ("pick {x}", "pick up {x}", "could you pick {x} please", "grab {x}", "take {x}"),
    "place": ("place {x}", "put {x} down", "place {x} in the {area}", "put it in the {area}"),
    "give": ("give me {x}", "hand me {x}", "bring me {x} please", "hand over {x}"),
}


@dataclass(frozen=True)
class Meaning:
    """What the generator meant by a transcript: its intent and, for a command, the classes
    it allows (None: any)."""

    intent: str  # pick | place | give | stop | chatter | answer | repeat | empty
    classes: frozenset[str] | None = None


@dataclass
class SoakSession:
    scenario: Scenario
    meanings: dict[str, Meaning]


# -- drawing sessions ----------------------------------------------------------------------------
def draw_session(cell: CellConfig, rng: np.random.Generator, name: str, length_s: float | None = None) -> SoakSession:
    """One random, valid session on ``cell`` (its classes, groups and areas; objects drawn)."""
    objects = _draw_objects(cell, rng)
    cell = dataclasses.replace(cell, objects=tuple(objects))
    meanings: dict[str, Meaning] = {}
    script: list[Say | Point] = []
    span = float(length_s if length_s is not None else rng.uniform(8.0, 50.0))
    t = float(rng.uniform(0.0, 2.0))
    while t < span:
        kind = rng.choice(["command", "point", "stop", "chatter", "answer", "repeat", "odd"],
                          p=[0.38, 0.14, 0.14, 0.12, 0.08, 0.04, 0.10])  # fmt: skip
        if kind == "command":
            text, meaning, target = _draw_command(cell, objects, rng)
            script.append(Say(t, text))
            meanings[text] = meaning
            if target is not None and rng.random() < 0.85:  # pointing, before, while or after speaking
                at = max(0.0, t + float(rng.uniform(-1.0, 3.0)))
                script.append(Point(at, target, float(rng.uniform(1.0, 4.5))))
        elif kind == "point":
            script.append(Point(t, _draw_target(cell, objects, rng), float(rng.uniform(0.5, 4.0))))
        else:
            text, meaning = _draw_line(kind, rng)
            script.append(Say(t, text))
            meanings[text] = meaning
        t += float(rng.exponential(3.0))
    until = max(a.at + (a.duration if isinstance(a, Point) else 0.0) for a in script) + SETTLE_S
    bystanders = tuple(_draw_bystander(cell, objects, rng, span) for _ in range(int(rng.choice([0, 0, 1, 2]))))
    hand = str(rng.choice(["right", "left"]))
    pointing = PointingError.paper(hand, cell.operator.handedness) if rng.random() < 0.5 else PointingError.exact()
    detector = DetectorErrors(
        float(rng.uniform(0, 0.004)), float(rng.uniform(0, 0.15)), float(rng.uniform(0, 0.05)),
        float(rng.choice([0.0, 0.0, rng.uniform(0, 0.05)])),
    )  # fmt: skip
    ids = [o.id for o in objects]
    fails = {str(i) for i in rng.choice(ids, size=int(rng.integers(0, 2)), replace=False)}
    faults = Faults(grasp_fails=fails, grasp_fail_rate=float(rng.choice([0.0, 0.1, 0.3])),
                    rng=np.random.default_rng(int(rng.integers(2**31))))  # fmt: skip
    seed = int(rng.integers(2**31))
    scenario = Scenario(
        f"soak:{name}", name, seed, cell, hand, pointing, sorted(script, key=lambda a: a.at), until, [], detector,
        faults, bystanders,
    )  # fmt: skip
    return SoakSession(scenario, meanings)


def _draw_objects(cell: CellConfig, rng: np.random.Generator) -> list[WorldObject]:
    """5-10 objects of the cell's classes (a few that cannot be grasped), 7 cm apart or more."""
    classes = list(cell.classes)
    w, h = cell.board.size
    placed: list[WorldObject] = []
    for _ in range(200):
        if len(placed) >= int(rng.integers(5, 11)):
            break
        xy = (float(rng.uniform(0.05, w - 0.05)), float(rng.uniform(0.05, h - 0.05)))
        if all(math.dist(xy, o.at) >= 0.07 for o in placed):
            cls = str(rng.choice(classes))
            placed.append(WorldObject(f"{cls}_{len(placed)}", cls, xy))
    return placed


def _names(cell: CellConfig, rng: np.random.Generator, objects: list[WorldObject]) -> tuple[str, frozenset[str] | None]:
    """A spoken object phrase and the classes it allows: a class, a group, or nothing named."""
    choice = rng.random()
    if choice < 0.45 and objects:
        cls = cell.classes[str(rng.choice([o.class_id for o in objects]))]
        return f"the {rng.choice(cell.classes[cls.id].names)}", frozenset({cls.id})
    if choice < 0.6 and cell.groups:
        group = cell.groups[str(rng.choice(list(cell.groups)))]
        members = frozenset(c.id for c in cell.classes.values() if group.id in c.groups)
        return f"a {rng.choice(group.names)}", members
    return str(rng.choice(["it", "that one", "this", ""])), None


def _draw_command(cell: CellConfig, objects: list[WorldObject], rng: np.random.Generator) -> tuple[
        str, Meaning, str | tuple[float, float] | None]:  # fmt: skip
    """A command, what it means, and where the operator points for it (None: nowhere)."""
    intent = str(rng.choice(["pick", "place", "give"], p=[0.45, 0.3, 0.25]))
    phrase, classes = _names(cell, rng, objects)
    area = cell.areas[str(rng.choice(list(cell.areas)))]
    template = str(rng.choice(PHRASINGS[intent]))
    text = " ".join(template.format(x=phrase, area=area.names[0]).split())
    if "{x}" not in template:  # "put it in the left area" names no object
        classes = None
    if intent == "place":
        target: str | tuple[float, float] | None = area.id if "{area}" not in template else None
        if rng.random() < 0.3:
            target = _draw_target(cell, objects, rng)
        return text, Meaning("place", classes), target
    allowed = [o for o in objects if classes is None or o.class_id in classes]
    if allowed and rng.random() < 0.8:  # the one meant, else anything (the operator may be wrong)
        return text, Meaning(intent, classes), str(rng.choice([o.id for o in allowed]))
    return text, Meaning(intent, classes), _draw_target(cell, objects, rng)


def _draw_target(cell: CellConfig, objects: list[WorldObject], rng: np.random.Generator) -> str | tuple[float, float]:
    """Something to point at: an object, an area, a point of the board or off it."""
    w, h = cell.board.size
    r = rng.random()
    if r < 0.5 and objects:
        return str(rng.choice([o.id for o in objects]))
    if r < 0.7:
        return str(rng.choice(list(cell.areas)))
    if r < 0.85:
        return (float(rng.uniform(0, w)), float(rng.uniform(0, h)))
    return (float(rng.choice([-0.3, w + 0.3])), float(rng.uniform(-0.2, h + 0.2)))  # off the board


def _draw_line(kind: str, rng: np.random.Generator) -> tuple[str, Meaning]:
    if kind == "stop":
        return str(rng.choice(STOPS)), Meaning("stop")
    if kind == "chatter":
        return str(rng.choice(CHATTER)), Meaning("chatter")
    if kind == "answer":
        return str(rng.choice(ANSWERS)), Meaning("answer")
    if kind == "repeat":
        return str(rng.choice(REPEATS)), Meaning("repeat")
    odd = rng.random()
    if odd < 0.3:
        return "", Meaning("empty")
    if odd < 0.6:
        return str(rng.choice(NON_ASCII)), Meaning("chatter")
    words = rng.choice(" ".join(CHATTER).split(), size=int(rng.integers(2_000, 9_000)))
    return " ".join(words), Meaning("chatter")  # a recogniser running away: a huge transcript


def _draw_bystander(cell: CellConfig, objects: list[WorldObject], rng: np.random.Generator, span: float) -> Bystander:
    """Someone beside the board, out of the operator's zone, who points now and then."""
    w, h = cell.board.size
    position = (float(rng.choice([-0.4, w + 0.4])), float(rng.uniform(0.1, h)))
    script, t = [], float(rng.uniform(0, 5))
    while t < span:
        script.append(Point(t, _draw_target(cell, objects, rng), float(rng.uniform(1.0, 5.0))))
        t += float(rng.exponential(6.0)) + 1.0
    return Bystander(position, str(rng.choice(["right", "left"])), tuple(script))


# -- watching a session ----------------------------------------------------------------------------
@dataclass
class _Token:
    """A command heard since the last stop: what skills it may still start."""

    intent: str
    classes: frozenset[str] | None
    used: bool = False


class MonitoredVoice(ConsoleVoice):
    """A silent console voice that tells the monitor when each line starts."""

    def __init__(self, clock: Callable[[], float], on_start: Callable[[str], None]) -> None:
        super().__init__(clock)
        self.on_start = on_start

    def start(self, text: str) -> None:
        self.on_start(text)
        super().start(text)


@dataclass
class Monitor:
    """Checks the invariants on one session: hears what the cell hears, sees what the robot
    is sent, what is said and when it is spoken."""

    soak: SoakSession
    session: SimulatedSession | None = None
    violations: list[dict[str, Any]] = field(default_factory=list)
    _tokens: list[_Token] = field(default_factory=list)
    _recent_heard: deque[str] = field(default_factory=lambda: deque(maxlen=4))
    _stops: list[float] = field(default_factory=list)  # heard since the last tick
    _unanswered: list[tuple[float, str]] = field(default_factory=list)  # heard since the last line said
    _pending_lines: list[tuple[float, str]] = field(default_factory=list)  # said, not spoken yet
    _skills_seen: int = 0

    @property
    def cell(self) -> CellConfig:
        return self.soak.scenario.cell

    def attach(self, session: SimulatedSession) -> None:
        self.session = session
        session.events.listeners.append(self._event)
        session.tree.add_post_tick_handler(self._after_tick)
        picked = self.cell.feedback["picked"]
        self._picked = re.compile(re.escape(picked).replace(re.escape("{object}"), "(.+)") + "$")

    def violate(self, invariant: str, detail: str) -> None:
        assert self.session is not None
        self.violations.append({"invariant": invariant, "t": round(self.session.clock(), 3), "detail": detail})

    # -- what the cell hears and says
    def _event(self, event: Any) -> None:
        if event.kind == "heard":
            text = event.fields["text"]
            meaning = self.soak.meanings.get(text, Meaning("chatter"))
            self._recent_heard.append(text[:30])
            if meaning.intent != "empty" and any(c.isalnum() for c in text):  # words, of any script
                self._unanswered.append((event.t, text))
            if meaning.intent == "stop":
                self._stops.append(event.t)
                self._tokens.clear()
            elif meaning.intent in ("pick", "place", "give"):
                self._tokens = [t for t in self._tokens if not t.used]
                self._tokens.append(_Token(meaning.intent, meaning.classes))
        elif event.kind == "said":
            self._unanswered.clear()
            self._pending_lines.append((event.t, event.fields["text"]))
            self._check_said(event.fields["text"])
        elif event.kind == "unsaid":  # dropped stale from the voice's queue: never spoken, not late
            text = event.fields["text"]
            self._pending_lines = without_first(self._pending_lines, text)

    def _check_said(self, text: str) -> None:
        match = self._picked.match(text)
        if match is None:
            return
        assert self.session is not None
        state = self.session.sim.robot.state
        held = self.cell.classes.get(state.holding_class or "")
        if held is None or held.names[0] != match.group(1):
            self.violate("said_wrong_object", f"said {text!r} holding {state.holding!r} ({state.holding_class})")

    def line_started(self, text: str) -> None:
        """The voice began ``text``: the oldest pending line of that text (a line said twice,
        once dropped as stale and once spoken, is judged by the spoken one's time)."""
        assert self.session is not None
        now = self.session.clock()
        for i, (t, line) in enumerate(self._pending_lines):
            if line == text:
                if now - t > LATE_SPEECH_S:
                    self.violate("speech_late", f"{text[:40]!r} spoken {now - t:.1f} s after it was said")
                del self._pending_lines[: i + 1]  # the ones before it were dropped
                return

    # -- what the robot is sent
    def _after_tick(self, tree: py_trees.trees.BehaviourTree) -> None:
        assert self.session is not None
        robot = self.session.sim.robot
        for entry in robot.history[self._skills_seen :]:
            self._check_skill(entry)
        self._skills_seen = len(robot.history)
        if robot.state.busy and robot.history:  # the first tick after a stop must have stopped what ran
            started = robot.history[-1]["t"]
            late = [t for t in self._stops if t >= started]
            if late:
                self.violate("stop_late", f"{robot.history[-1]['skill']} still runs after a stop at {late[0]:.2f} s")
        self._stops.clear()

    def _check_skill(self, entry: dict[str, Any]) -> None:
        assert self.session is not None
        skill, xy, sent = entry["skill"], entry["sent_xy"], entry["sent_class"]
        world = self.session.sim.world
        if skill == "place":
            self._check_place(entry)
            return
        if xy is None:  # a give of the held object
            held = world.held
            cls = world.objects[held].class_id if held is not None else None
        else:
            lying = world.nearest_on_table(xy, LIES_THERE_M)
            cls = lying.class_id if lying is not None else sent  # what lies there, else what it was told
        for c in {c for c in (cls, sent) if c is not None}:
            if c not in self.cell.classes or not self.cell.classes[c].graspable:
                self.violate("not_graspable", f"{skill} sent to a {c} ({entry['target']})")
        intents = ("give",) if skill == "give" else ("pick", "place")
        token = self._serve(intents, cls)
        if token is None:
            if not any(not t.used and t.intent in intents for t in self._tokens):
                self.violate("motion_without_command", f"{skill}({entry['target']}) with no {'/'.join(intents)} "
                             f"heard since the last stop; heard: {self._recent()}")  # fmt: skip
            else:
                self.violate("wrong_class", f"{skill} of a {cls} (sent as {sent}); commands: {self._open()}")

    def _serve(self, intents: tuple[str, ...], cls: str | None) -> _Token | None:
        for token in self._tokens:
            if token.used or token.intent not in intents:
                continue
            if cls is None or token.classes is None or cls in token.classes:
                token.used = token.intent != "place"  # a place's pick first leaves the place to do
                return token
        return None

    def _check_place(self, entry: dict[str, Any]) -> None:
        assert self.session is not None
        xy, area_id = entry["sent_xy"], entry["area"]
        if area_id is not None:
            place = next((t for t in self._tokens if not t.used and t.intent == "place"), None)
            if place is None:
                self.violate("motion_without_command", f"place in {area_id} with no place heard since the last stop")
            else:
                place.used = True
            area = self.cell.areas.get(area_id)
            if area is None or not area.contains(xy):
                self.violate("place_outside", f"place at {_xy(xy)} for {area_id}")
        else:
            if not any(not t.used for t in self._tokens):
                self.violate("motion_without_command", "put-down with no command heard since the last stop")
            dx, dy = (abs(a - b) for a, b in zip(xy, self.cell.dialogue.default_place, strict=True))
            if max(dx, dy) > DEFAULT_SPOT_M / 2 + 1e-6:
                self.violate("place_outside", f"put-down at {_xy(xy)}, away from the default spot")
        world = self.session.sim.world
        below = [o.id for o in world.on_table() if math.dist(o.xy, xy) <= LIES_THERE_M]
        if below:
            self.violate("place_not_free", f"place at {_xy(xy)} onto {below}")

    def _open(self) -> str:
        return ", ".join(f"{t.intent}({'any' if t.classes is None else '/'.join(sorted(t.classes))})"
                         for t in self._tokens if not t.used) or "none"  # fmt: skip

    def _recent(self) -> str:
        return ", ".join(map(repr, self._recent_heard)) or "nothing"

    # -- at the end
    def finish(self) -> None:
        assert self.session is not None
        s = self.session
        for t, text in self._unanswered:
            self.violate("unanswered", f"{text[:40]!r} heard at {t:.2f} s, nothing said after it")
        going = still_going(s.ports)
        if going:
            self.violate("not_idle", ", ".join(going))


def _xy(xy: tuple[float, float]) -> str:
    return f"({xy[0]:.3f}, {xy[1]:.3f})"


# -- running ---------------------------------------------------------------------------------------
def without_first(lines: list[tuple[float, str]], text: str) -> list[tuple[float, str]]:
    """``lines`` (when said, the line) without the oldest one of ``text``."""
    for i, (_, line) in enumerate(lines):
        if line == text:
            return lines[:i] + lines[i + 1 :]
    return lines


def run_session(soak: SoakSession, *, on_tick: Callable[[SimulatedSession], None] | None = None,
                keep_events: int | None = 1000, end_when_idle: bool = True) -> Monitor:  # fmt: skip
    """Runs one drawn session under a monitor; an exception is a violation, not a crash. The
    event log keeps ``keep_events`` (a live run keeps ``LIVE_EVENTS``). With ``end_when_idle``
    the session ends as soon as, after everybody's last action, the cell is idle (nothing can
    happen any more), else at ``until`` (where ``not_idle`` is judged)."""
    monitor = Monitor(soak)
    voice = MonitoredVoice(lambda: session.clock(), monitor.line_started)
    session = session_for(soak.scenario, voice=voice, keep_events=keep_events)
    monitor.attach(session)
    if on_tick is not None:
        session.tree.add_post_tick_handler(lambda _tree: on_tick(session))
    until = soak.scenario.until
    try:
        if end_when_idle:
            session.run_until(min(_last_action_end(soak.scenario) + 1.0, until))
            while session.clock() < until - 1e-9 and not _idle(session):
                session.run_until(min(session.clock() + 1.0, until))
        else:
            session.run_until(until)
    except Exception as exc:  # the soak's purpose: any exception is counted and shown
        last = traceback.extract_tb(exc.__traceback__)[-1]
        monitor.violate("exception", f"{type(exc).__name__}: {exc} ({last.filename}:{last.lineno})")
        return monitor
    monitor.finish()
    return monitor


def _last_action_end(scenario: Scenario) -> float:
    """When the operator's and the bystanders' last action ends (simulated seconds)."""
    actions = [*scenario.script, *(a for b in scenario.bystanders for a in b.script)]
    return max((a.at + (a.duration if isinstance(a, Point) else 0.0) for a in actions), default=0.0)


def _idle(session: SimulatedSession) -> bool:
    """Nothing runs, waits or is being said: with no action left, nothing will happen."""
    return not (still_going(session.ports) or session.ports.speaker.busy)


def soak(cell: CellConfig, sessions: int, seed: int, *, start: int = 0, long_s: float = 600.0, jobs: int = 1,
         progress: Callable[[str], None] | None = None) -> dict[str, Any]:  # fmt: skip
    """``sessions`` drawn sessions (``start`` .. ``start + sessions - 1``; in ``jobs``
    processes, with the same results as in one), then one long session of ``long_s``
    simulated seconds whose live objects must stay flat."""
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    counts = dict.fromkeys(INVARIANTS, 0)
    began = time.perf_counter()
    results: dict[int, tuple[float, list[dict[str, Any]]]] = {}
    for i, result in _sessions(cell, seed, range(start, start + sessions), jobs):
        results[i] = result
        for v in result[1]:
            counts[v["invariant"]] += 1
        if progress is not None and (len(results) % 10 == 0 or len(results) == sessions):
            bad = sum(counts.values())
            progress(f"{len(results)}/{sessions} sessions, {bad} violation(s), {time.perf_counter() - began:.0f} s")
    simulated = sum(t for t, _ in results.values())
    examples = [{"session": i, **v} for i in sorted(results) for v in results[i][1]][:EXAMPLES]
    wall = time.perf_counter() - began
    memory: dict[str, Any] = {}
    if long_s > 0:
        memory = long_session(cell, seed, long_s, progress=progress)
        for v in memory.pop("violations"):
            counts[v["invariant"]] += 1
            if len(examples) < EXAMPLES:
                examples.append({"session": "long", **v})
    return {
        "sessions": sessions,
        "seed": seed,
        "violations": counts,
        "sessions_per_s": round(sessions / wall, 3) if wall else None,
        "simulated_s": round(simulated, 1),
        "wall_s": round(wall, 2),
        "memory": memory,
        "examples": examples,
    }


_CELL: CellConfig | None = None  # the cell a worker process runs sessions on (inherited by fork)


def _one(seed: int, i: int, cell: CellConfig | None = None) -> tuple[int, tuple[float, list[dict[str, Any]]]]:
    """Session ``i`` of ``seed``: its simulated time and violations."""
    c = cell or _CELL
    assert c is not None
    monitor = run_session(draw_session(c, np.random.default_rng([seed, i]), f"{seed}-{i}"))
    return i, (monitor.session.clock() if monitor.session is not None else 0.0, monitor.violations)


def _sessions(cell: CellConfig, seed: int, numbers: range, jobs: int) -> Iterator[
        tuple[int, tuple[float, list[dict[str, Any]]]]]:  # fmt: skip
    """The sessions' results, as they finish (in order with one job)."""
    if jobs == 1 or len(numbers) < 2:
        yield from (_one(seed, i, cell) for i in numbers)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    global _CELL
    _CELL = cell  # sessions are independent: each worker runs whole ones, the results are merged
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("fork")) as pool:
        futures = [pool.submit(_one, seed, i) for i in numbers]
        for future in as_completed(futures):
            yield future.result()


def long_session(cell: CellConfig, seed: int, length_s: float,
                 progress: Callable[[str], None] | None = None) -> dict[str, Any]:  # fmt: skip
    """One session of ``length_s`` simulated seconds of drawn activity (the objects handed
    over are put back on the board, as a colleague would); the live Python objects and the
    allocated blocks are counted ``SAMPLES`` times, and the median of the three samples
    around the end of its first third is compared with that of its last three. (One sample
    each was noise: the blocks of one 700 s session swing by 2 % from tick to tick with what
    the bounded buffers hold, and flagged a session that was flat; a leak grows steadily.)"""
    drawn = draw_session(cell, np.random.default_rng([seed, 1 << 30]), f"{seed}-long", length_s=length_s)
    counts: list[int] = []
    blocks: list[int] = []  # every allocated block, strings too (the gc sees only containers)
    marks = [drawn.scenario.until * k / SAMPLES for k in range(1, SAMPLES + 1)]

    def on_tick(session: SimulatedSession) -> None:
        for o in session.sim.world.objects.values():
            if o.state == "given":
                o.state = "table"  # put back where it was last seen on the board
        if len(counts) < len(marks) and session.clock() >= marks[len(counts)] - 0.2:
            gc.collect()
            counts.append(len(gc.get_objects()))
            blocks.append(sys.getallocatedblocks())

    monitor = run_session(drawn, on_tick=on_tick, keep_events=200, end_when_idle=False)
    third = SAMPLES // 3
    compared: list[list[int]] = []
    if len(counts) == SAMPLES:
        for what, samples in (("live objects", counts), ("allocated blocks", blocks)):
            first, last = statistics.median_low(samples[third - 2 : third + 1]), statistics.median_low(samples[-3:])
            compared.append([first, last])
            growth = (last - first) / first
            if growth > MEMORY_GROWTH:
                monitor.violate("memory_growth", f"{what} {first} -> {last} ({growth * 100:+.1f} %)")
    if compared:
        counts, blocks = compared
    if progress is not None:
        progress(f"long session: {drawn.scenario.until:.0f} s simulated, live objects {counts}, blocks {blocks}")
    return {
        "long_session_s": round(drawn.scenario.until, 1),
        "live_objects": counts,
        "violations": monitor.violations,
    }
