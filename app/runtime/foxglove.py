"""Foxglove's well-known message schemas (JSON encoding), so that a recording opens in
Foxglove with no plug-in: ``foxglove.Log`` for events, ``foxglove.SceneUpdate`` for the
workplane map (3D panel), ``foxglove.CompressedImage`` for camera images and
``foxglove.ImageAnnotations`` for what perception saw in them (the camera panel draws them
over the image). The schemas are
the subsets of https://docs.foxglove.dev/docs/visualization/message-schemas that this project
writes; field names and types are Foxglove's.
"""

from __future__ import annotations

import base64
from collections.abc import Sequence
from typing import Any

from app.runtime.narration import in_words
from skills.events import Event

WORKPLANE_FRAME = "workplane"

_TIME = {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}}
_VEC3 = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
_QUAT = {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}}
_POSE = {"type": "object", "properties": {"position": _VEC3, "orientation": _QUAT}}
_COLOR = {"type": "object", "properties": {k: {"type": "number"} for k in "rgba"}}
_SHAPE = {"type": "object", "properties": {"pose": _POSE, "size": _VEC3, "color": _COLOR}}
_LINE = {"type": "object", "properties": {
    "type": {"type": "integer", "description": "0 line strip, 1 line loop, 2 line list"},
    "pose": _POSE, "thickness": {"type": "number"}, "scale_invariant": {"type": "boolean"},
    "points": {"type": "array", "items": _VEC3}, "color": _COLOR,
    "colors": {"type": "array", "items": _COLOR},
    "indices": {"type": "array", "items": {"type": "integer"}}}}  # fmt: skip
_TEXT = {"type": "object", "properties": {
    "pose": _POSE, "billboard": {"type": "boolean"}, "font_size": {"type": "number"},
    "scale_invariant": {"type": "boolean"}, "color": _COLOR, "text": {"type": "string"}}}  # fmt: skip
_ENTITY = {"type": "object", "properties": {
    "timestamp": _TIME, "frame_id": {"type": "string"}, "id": {"type": "string"}, "lifetime": _TIME,
    "frame_locked": {"type": "boolean"},
    "metadata": {"type": "array", "items": {"type": "object", "properties": {
        "key": {"type": "string"}, "value": {"type": "string"}}}},
    **{k: {"type": "array", "items": {}} for k in ("arrows", "cylinders", "triangles", "models")},
    "cubes": {"type": "array", "items": _SHAPE}, "spheres": {"type": "array", "items": _SHAPE},
    "lines": {"type": "array", "items": _LINE}, "texts": {"type": "array", "items": _TEXT}}}  # fmt: skip

_POINT2 = {"type": "object", "properties": {k: {"type": "number"} for k in "xy"}}
_NUMBER = {"type": "number"}
_ANNOTATIONS = {
    "circles": {"type": "array", "items": {"type": "object", "properties": {
        "timestamp": _TIME, "position": _POINT2, "diameter": _NUMBER, "thickness": _NUMBER,
        "fill_color": _COLOR, "outline_color": _COLOR}}},
    "points": {"type": "array", "items": {"type": "object", "properties": {
        "timestamp": _TIME,
        "type": {"type": "integer", "description": "1 points, 2 line loop, 3 line strip, 4 line list"},
        "points": {"type": "array", "items": _POINT2}, "outline_color": _COLOR,
        "outline_colors": {"type": "array", "items": _COLOR}, "fill_color": _COLOR, "thickness": _NUMBER}}},
    "texts": {"type": "array", "items": {"type": "object", "properties": {
        "timestamp": _TIME, "position": _POINT2, "text": {"type": "string"}, "font_size": _NUMBER,
        "text_color": _COLOR, "background_color": _COLOR}}},
}  # fmt: skip

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.Log": {"title": "foxglove.Log", "type": "object", "properties": {
        "timestamp": _TIME, "level": {"type": "integer", "description": "1 debug, 2 info, 3 warning, 4 error, 5 fatal"},
        "message": {"type": "string"}, "name": {"type": "string"}, "file": {"type": "string"},
        "line": {"type": "integer"}}},
    "foxglove.SceneUpdate": {"title": "foxglove.SceneUpdate", "type": "object", "properties": {
        "deletions": {"type": "array", "items": {"type": "object"}}, "entities": {"type": "array", "items": _ENTITY}}},
    "foxglove.CompressedImage": {"title": "foxglove.CompressedImage", "type": "object", "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"},
        "data": {"type": "string", "contentEncoding": "base64"}, "format": {"type": "string"}}},
    "foxglove.ImageAnnotations": {"title": "foxglove.ImageAnnotations", "type": "object", "properties": _ANNOTATIONS},
}  # fmt: skip

LEVELS = {"error": 4, "notice": 3, "said": 2, "heard": 2, "decision": 2, "snap": 2, "skill": 2}


def stamp(t: float, epoch_ns: int = 0) -> dict[str, int]:
    """Session seconds as Foxglove's ``{sec, nsec}`` on the wall clock (``epoch_ns``: when the
    session clock read 0, see :mod:`app.runtime.recording`)."""
    ns = epoch_ns + max(0, round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def log_message(event: Event, epoch_ns: int = 0) -> dict[str, Any]:
    """An event as a ``foxglove.Log``: the kind names the logger, the message is the event in
    words (:func:`~app.runtime.narration.in_words`; the fields go to their own channel)."""
    words = in_words(event)
    return {"timestamp": stamp(event.t, epoch_ns), "level": LEVELS.get(event.kind, 1), "message": words,
            "name": event.kind, "file": "", "line": 0}  # fmt: skip


def image_message(t: float, jpeg: bytes, frame_id: str, epoch_ns: int = 0) -> dict[str, Any]:
    return {
        "timestamp": stamp(t, epoch_ns),
        "frame_id": frame_id,
        "data": base64.b64encode(jpeg).decode(),
        "format": "jpeg",
    }


def image_annotations(t: float, shapes: Sequence[Any], epoch_ns: int = 0) -> dict[str, Any]:
    """Shapes in an image's pixels (:class:`~app.runtime.annotation.Shape`: the same that
    draw the picture) as a ``foxglove.ImageAnnotations``: lines and arrows as line strips (a
    closed line as a loop), circles, and texts at their box's lower left."""
    ts = stamp(t, epoch_ns)
    out: dict[str, list[dict[str, Any]]] = {"circles": [], "points": [], "texts": []}
    clear = {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0}
    for sh in shapes:
        b, g, r = sh.colour
        colour = {"r": r / 255, "g": g / 255, "b": b / 255, "a": 1.0}
        at = [{"x": float(u), "y": float(v)} for u, v in sh.points]
        if sh.kind in ("line", "arrow"):
            out["points"].append({"timestamp": ts, "type": 2 if sh.closed else 3, "points": at,
                                  "outline_color": colour, "outline_colors": [], "fill_color": clear,
                                  "thickness": float(sh.thickness)})  # fmt: skip
        elif sh.kind == "circle":
            out["circles"].append({"timestamp": ts, "position": at[0], "diameter": 2.0 * sh.radius,
                                   "thickness": float(sh.thickness), "fill_color": colour if sh.filled else clear,
                                   "outline_color": colour})  # fmt: skip
        elif sh.kind == "text":
            size = round(26 * sh.scale)
            corner = {"x": at[0]["x"] + 3, "y": at[0]["y"] + size + 3}
            dark = {"r": 0.1, "g": 0.1, "b": 0.1, "a": 0.7}  # the picture's dark box
            out["texts"].append({"timestamp": ts, "position": corner, "text": sh.text, "font_size": float(size),
                                 "text_color": colour, "background_color": dark})  # fmt: skip
    return out


def _pose(x: float, y: float, z: float = 0.0) -> dict[str, Any]:
    return {"position": {"x": x, "y": y, "z": z}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}


def _color(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


ARM_COLOURS = {"right": _color(0.85, 0.2, 0.2), "left": _color(0.2, 0.35, 0.9)}


def scene_update(t: float, scene: dict[str, Any], epoch_ns: int = 0) -> dict[str, Any]:
    """The workplane map of a tick record (:meth:`SessionObserver.scene`) as a
    ``foxglove.SceneUpdate`` in the ``workplane`` frame: the board, the areas, the detections
    (with id and class), each person's gesture hits and mean per arm, the selected target,
    and the robot's arm (its links' origins joined, a sphere at each, the gripper's state)."""
    ts, entities = stamp(t, epoch_ns), []

    def entity(eid: str, **shapes: Any) -> None:
        entities.append({"timestamp": ts, "frame_id": WORKPLANE_FRAME, "id": eid, "lifetime": stamp(0.0),
                         "frame_locked": True, "metadata": [], "arrows": [], "cylinders": [], "triangles": [],
                         "models": [], "cubes": [], "spheres": [], "lines": [], "texts": [], **shapes})  # fmt: skip

    w, h = scene["board"]
    entity("board", cubes=[{"pose": _pose(w / 2, h / 2, -0.002), "size": {"x": w, "y": h, "z": 0.004},
                            "color": _color(0.93, 0.93, 0.9)}])  # fmt: skip
    for a in scene["areas"]:
        (cx, cy), (sx, sy) = a["center"], a["size"]
        corners = [(cx - sx / 2, cy - sy / 2), (cx + sx / 2, cy - sy / 2), (cx + sx / 2, cy + sy / 2),
                   (cx - sx / 2, cy + sy / 2)]  # fmt: skip
        entity(f"area/{a['id']}",
               lines=[{"type": 1, "pose": _pose(0, 0), "thickness": 0.004, "scale_invariant": False,
                       "points": [{"x": x, "y": y, "z": 0.001} for x, y in corners], "color": _color(0.2, 0.6, 0.3),
                       "colors": [], "indices": []}],
               texts=[_text(cx, cy, a["id"], _color(0.1, 0.4, 0.2))])  # fmt: skip
    for d in scene["detections"]:
        entity(f"object/{d['id']}",
               cubes=[{"pose": _pose(d["x"], d["y"], 0.01), "size": {"x": 0.02, "y": 0.02, "z": 0.02},
                       "color": _color(0.35, 0.35, 0.4)}],
               texts=[_text(d["x"], d["y"] + 0.025, f"{d['id']} ({d['class']})", _color(0.1, 0.1, 0.1))])  # fmt: skip
    for g in scene["gestures"]:
        colour = ARM_COLOURS.get(g["arm"], _color(0.5, 0.5, 0.5))
        spheres = [{"pose": _pose(x, y, 0.004), "size": {"x": 0.008, "y": 0.008, "z": 0.008}, "color": colour}
                   for x, y in g["hits"]]  # fmt: skip
        mx, my = g["mean"]
        spheres.append({"pose": _pose(mx, my, 0.006), "size": {"x": 0.02, "y": 0.02, "z": 0.02}, "color": colour})
        operator = " (operator)" if g["person"] == scene["operator"] else ""
        entity(f"gesture/{g['person']}/{g['arm']}", spheres=spheres,
               texts=[_text(mx, my - 0.03, f"person {g['person']} {g['arm']}{operator}", colour)])  # fmt: skip
    arm = scene.get("arm")
    if arm:  # the robot's links, as a line through their origins with a sphere at each
        grey = _color(0.55, 0.55, 0.58)
        points = [{"x": x, "y": y, "z": z} for x, y, z in arm["links"]]
        grip = f"holding {arm['holding']}" if arm["holding"] else f"gripper open {arm['opening'] * 100:.1f} cm"
        hx, hy, hz = arm["links"][-1]
        entity("robot/arm", lines=[{"type": 0, "pose": _pose(0, 0), "thickness": 0.06, "scale_invariant": False,
                                    "points": points, "color": grey, "colors": [], "indices": []}],
               spheres=[{"pose": _pose(*p), "size": {"x": 0.08, "y": 0.08, "z": 0.08}, "color": grey}
                        for p in arm["links"]],
               texts=[{**_text(hx, hy, grip, _color(0.1, 0.1, 0.1)), "pose": _pose(hx, hy, hz + 0.05)}])  # fmt: skip
    for s in scene["selected"]:
        entity(f"selected/{s['role']}",
               spheres=[{"pose": _pose(s["x"], s["y"], 0.02), "size": {"x": 0.05, "y": 0.05, "z": 0.002},
                         "color": _color(1.0, 0.75, 0.0, 0.6)}])  # fmt: skip
    return {"deletions": [{"timestamp": ts, "type": 1, "id": ""}], "entities": entities}


def _text(x: float, y: float, text: str, colour: dict[str, float]) -> dict[str, Any]:
    return {"pose": _pose(x, y, 0.03), "billboard": True, "font_size": 12.0, "scale_invariant": True,
            "color": colour, "text": text}  # fmt: skip
