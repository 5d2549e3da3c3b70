"""The speech node (``python -m app ros speech [--wav F ...]``): each transcript on
``speech/transcript`` (``Transcript``: the recogniser's confidence, and whether the stop
detector gave it), from the microphone or from WAV files. The decision node, which asks back
on a motion heard with low confidence, is the one that parses it."""

from __future__ import annotations

from collections.abc import Callable

import rospy
from pointing_cell_msgs.msg import Transcript

from app.cell import CellConfig
from app.ros import master
from app.ros.convert import transcript_msg
from app.ros.master import init_node
from app.ros.topics import TRANSCRIPTS
from modalities.asr.engines import recogniser
from modalities.asr.stop import StopSpotter

CLOSE_S = 8.0  # how long the node waits, as it ends, for the decode under way


def run(cell: CellConfig, wavs: list[str] | None, gap_s: float = 4.0) -> None:
    from pathlib import Path

    from app.runtime.speech_sources import MicSource, WavSource

    init_node("speech")
    publisher = rospy.Publisher(TRANSCRIPTS, Transcript, queue_size=10)

    def hearer(stop_word: bool) -> Callable[[str, float | None], None]:
        def hear(text: str, confidence: float | None) -> None:
            said = "stop word" if stop_word else "heard"
            rospy.loginfo(f"{said}: {text}" + ("" if confidence is None else f" (confidence {confidence:.2f})"))
            publisher.publish(transcript_msg(text, confidence, stop_word, rospy.Time.now()))

        return hear

    engine, stops = recogniser(cell, cell.speech.engine, cell.speech.model), StopSpotter(cell)
    hear, on_stop = hearer(False), hearer(True)
    source = (WavSource(hear, engine, [Path(w) for w in wavs], gap_s, stops=stops, on_stop=on_stop) if wavs
              else MicSource(hear, engine, stops=stops, on_stop=on_stop))  # fmt: skip
    wait_for_listener(publisher, master.WAIT_S)  # recorded speech said to nobody would be lost
    if rospy.is_shutdown():
        return
    source.start()
    rospy.spin()
    source.close(CLOSE_S)  # a recogniser's native thread still decoding when the process exits aborts it


def wait_for_listener(publisher: rospy.Publisher, wait_s: float) -> None:
    """Until a node listens on ``publisher``'s topic (the decision node), at most ``wait_s``."""
    deadline = rospy.get_time() + wait_s
    if not publisher.get_num_connections():
        rospy.loginfo(f"waiting up to {wait_s:.0f} s for a listener on {publisher.resolved_name}")
    while not publisher.get_num_connections() and rospy.get_time() < deadline and not rospy.is_shutdown():
        rospy.sleep(0.1)
    if not publisher.get_num_connections() and not rospy.is_shutdown():
        rospy.logwarn(f"nobody listens on {publisher.resolved_name} after {wait_s:.0f} s: speaking anyway")
