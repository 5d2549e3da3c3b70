"""The speech node (``python -m app ros speech [--wav F ...]``): the recogniser's transcripts on
``speech_transcript`` (std_msgs/String), from the microphone or from WAV files."""

from __future__ import annotations

import rospy
from std_msgs.msg import String

from app.cell import CellConfig
from app.ros.master import init_node
from modalities.asr.sphinx import SphinxRecogniser


def run(cell: CellConfig, wavs: list[str] | None, gap_s: float = 4.0) -> None:
    from pathlib import Path

    from app.runtime.speech_sources import MicSource, WavSource

    init_node("speech")
    publisher = rospy.Publisher("speech_transcript", String, queue_size=10)

    def hear(text: str) -> None:
        rospy.loginfo(f"heard: {text}")
        publisher.publish(String(data=text))

    recogniser = SphinxRecogniser(cell)
    source = WavSource(hear, recogniser, [Path(w) for w in wavs], gap_s) if wavs else MicSource(hear, recogniser)
    rospy.sleep(1.0)  # let subscribers connect
    source.start()
    rospy.spin()
