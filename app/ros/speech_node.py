"""The speech node (``python -m app ros speech [--wav F ...]``): the recogniser's transcripts on
``speech_transcript`` (std_msgs/String), from the microphone or from WAV files."""

from __future__ import annotations

import rospy
from std_msgs.msg import String

from app.cell import CellConfig
from app.ros.master import init_node
from modalities.asr.engines import recogniser
from modalities.asr.stop import StopSpotter


def run(cell: CellConfig, wavs: list[str] | None, gap_s: float = 4.0) -> None:
    from pathlib import Path

    from app.runtime.speech_sources import MicSource, WavSource

    init_node("speech")
    publisher = rospy.Publisher("speech_transcript", String, queue_size=10)

    def hear(text: str, confidence: float | None) -> None:
        rospy.loginfo(f"heard: {text}" + ("" if confidence is None else f" (confidence {confidence:.2f})"))
        publisher.publish(String(data=text))

    engine, stops = recogniser(cell, cell.speech.engine, cell.speech.model), StopSpotter(cell)
    source = (WavSource(hear, engine, [Path(w) for w in wavs], gap_s, stops=stops) if wavs
              else MicSource(hear, engine, stops=stops))  # fmt: skip
    rospy.sleep(1.0)  # let subscribers connect
    source.start()
    rospy.spin()
