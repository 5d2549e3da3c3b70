"""What a live run says when the camera stops showing what the cell needs: nobody in view, no
board, no object. Each is said once, as a ``notice`` event, when it has lasted ``after_s``
seconds, and again only after it was seen and lost once more."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from app.cell import CellConfig
from skills.events import EventLog
from skills.perception import PerceptionFrame

AFTER_S = 3.0  # seconds of absence before it is said
BOARD_EVERY_S = 1.0  # how often the image is searched for the board's markers


@dataclass
class _Absence:
    """One thing the camera should show: since when it has been missing, and whether that was said."""

    what: str
    advice: str
    since: float | None = None
    said: bool = False

    def seen(self, present: bool, stamp: float, after_s: float, say: Callable[[str], None]) -> None:
        if present:
            self.since, self.said = None, False
            return
        self.since = stamp if self.since is None else self.since
        if not self.said and stamp - self.since >= after_s:
            say(f"{self.what} for {stamp - self.since:.0f} s: {self.advice}")
            self.said = True


@dataclass
class SceneWatch:
    """Watches the frames of a live run (:class:`~app.runtime.camera_thread.CameraThread` hands
    it each one with its colour image).

    Args:
        events: where the ``notice`` events go (the terminal prints them).
        board: the board's marker dictionary and corner ids, to look for in the image
            (None: the board is not watched).
        find_markers: image (BGR) -> the ids of the markers of a dictionary found in it.
        watch_objects: whether the pipeline runs a detector (else objects are not watched).
    """

    events: EventLog
    board: tuple[str, Sequence[int]] | None = None
    find_markers: Callable[[Any, str], Sequence[int]] | None = None
    watch_objects: bool = True
    after_s: float = AFTER_S
    _person: _Absence = field(default_factory=lambda: _Absence(
        "nobody seen", "is the operator in the camera's view, facing it, and lit?"))  # fmt: skip
    _board: _Absence = field(default_factory=lambda: _Absence(
        "no board marker seen", "is the board in view, or has the camera moved since it was calibrated?"))  # fmt: skip
    _objects: _Absence = field(default_factory=lambda: _Absence(
        "no object detected", "are the objects on the board and in view, and is the cell's perception.objects "
        "(or --objects) the detector they need?"))  # fmt: skip
    _board_checked: float = -float("inf")

    @staticmethod
    def for_cell(cell: CellConfig, events: EventLog, watch_objects: bool = True) -> SceneWatch:
        """The watch of ``cell``'s board markers (found with OpenCV's ArUco detector)."""
        board = cell.board
        return SceneWatch(events, (board.marker_dictionary, board.marker_ids), marker_ids, watch_objects)

    def frame(self, frame: PerceptionFrame, color_rgb: Any) -> None:
        """One frame: what it showed, and a notice for what has been missing long enough
        (``color_rgb`` None: poses from elsewhere, the board is not looked for)."""
        t = frame.stamp
        self._person.seen(bool(frame.people), t, self.after_s, self._say)
        if self.watch_objects and frame.detections is not None:
            self._objects.seen(bool(frame.detections), t, self.after_s, self._say)
        board, find = self.board, self.find_markers
        due = t - self._board_checked >= BOARD_EVERY_S
        if board is not None and find is not None and color_rgb is not None and due:
            self._board_checked = t
            found = set(find(color_rgb[..., ::-1], board[0]))
            self._board.seen(bool(found & set(board[1])), t, self.after_s, self._say)

    def _say(self, text: str) -> None:
        self.events.record("notice", text=text)


def marker_ids(image_bgr: Any, dictionary: str) -> list[int]:
    """The ids of the ArUco markers of ``dictionary`` found in the image."""
    from modalities.calibration import detect_markers

    return list(detect_markers(image_bgr, dictionary))
