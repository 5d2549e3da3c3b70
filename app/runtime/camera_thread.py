"""The live run's camera thread: the one perception pipeline over a camera, on a thread of
its own, so per-frame work never blocks the tick loop."""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from modalities.cameras import Camera
from skills.clock import Clock
from skills.events import EventLog
from skills.perception import PerceptionFrame, PerceptionPipeline


@dataclass
class CameraThread:
    """Runs ``pipeline`` over ``camera`` on its own thread until the camera ends or
    ``stopping`` is set; a camera or model failing mid-run is logged as an error event.

    ``on_frame`` sees each :class:`PerceptionFrame` (the live run's simulated robot follows
    the detections); ``on_image`` each colour image with its stamp (a recording); ``watch``
    each frame with its colour image (:class:`~app.runtime.scene_watch.SceneWatch`).
    """

    camera: Camera
    pipeline: PerceptionPipeline
    clock: Clock
    events: EventLog
    on_frame: Callable[[PerceptionFrame], None] | None = None
    on_image: Callable[[float, Any], None] | None = None
    watch: Callable[[PerceptionFrame, Any], None] | None = None
    stopping: threading.Event = field(default_factory=threading.Event)
    first: threading.Event = field(default_factory=threading.Event)  # the first frame has been through perception
    ended: threading.Event = field(default_factory=threading.Event)
    image: Any = None  # the latest colour image (RGB)

    def start(self) -> threading.Thread:
        thread = threading.Thread(target=self._run, name="perception", daemon=True)
        thread.start()
        return thread

    def _run(self) -> None:
        try:
            while not self.stopping.is_set():
                frame = self.camera.read()
                if frame is None:
                    break
                stamp = self.clock()
                self.image = frame.color_rgb
                if self.on_image is not None:
                    self.on_image(stamp, frame.color_rgb)
                result = self.pipeline.frame(stamp, frame.color_rgb, frame.depth)
                self.first.set()
                if self.on_frame is not None:
                    self.on_frame(result)
                if self.watch is not None:
                    self.watch(result, frame.color_rgb)
        except Exception as e:  # a camera or model failing mid-run: said, and the run ends
            self.events.record("error", what=f"perception stopped: {e}")
        finally:
            self.ended.set()
