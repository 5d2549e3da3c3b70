"""The drawing module marks what it says it marks, where it says."""

import numpy as np

from app.runtime.annotation import OPERATOR, Choice, draw_outcome

RED, MAGENTA = (0, 0, 255), (255, 0, 255)


def _has(image, uv, colour, radius=14):
    u, v = uv
    patch = image[v - radius : v + radius + 1, u - radius : u + radius + 1].astype(int)
    return bool(np.any(np.all(np.abs(patch - np.array(colour)) <= 30, axis=-1)))


def to_px(xy):
    return round(50 + xy[0] * 1000), round(650 - xy[1] * 1000)  # 1 px per mm, y up


def test_the_outcome_marks_the_meant_target_beside_a_wrong_selection():
    image = np.full((700, 900, 3), 230, np.uint8)
    choices = [Choice("pick", (0.25, 0.30), (0.35, 0.30), wrong=True), Choice("pick", (0.55, 0.30), (0.55, 0.30),
                                                                               wrong=False)]  # fmt: skip
    out = draw_outcome(image, to_px, {"left_area": ((0.68, 0.45), (0.2, 0.2))}, [("bb1", (0.25, 0.30), None)],
                       choices, ((0.5, 0.62), (0.3, 0.62)))  # fmt: skip
    assert out.shape[0] > image.shape[0]  # the legend has a band of its own below the board
    assert _has(out, to_px((0.25, 0.30)), MAGENTA) and _has(out, to_px((0.35, 0.30)), RED)
    assert _has(out, to_px((0.55, 0.30)), OPERATOR) and not _has(out, to_px((0.55, 0.30)), RED, 8)
    assert not _has(out[: image.shape[0]], to_px((0.45, 0.10)), RED, 30)  # nothing where nothing was


def test_a_session_without_a_wrong_selection_has_no_wrong_mark():
    image = np.full((700, 900, 3), 230, np.uint8)
    out = draw_outcome(image, to_px, {}, [], [Choice("give", (0.4, 0.1), (0.4, 0.1), wrong=False)],
                       ((0.5, 0.62), (0.3, 0.62)))  # fmt: skip
    assert not np.any(np.all(np.abs(out.astype(int) - np.array(RED)) <= 30, axis=-1))
