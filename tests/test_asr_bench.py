"""The speech bench measures what it says: its labels come from the generator, its rates from
the rows, its held-out voices are reported apart."""

import json
import subprocess
import sys

import pytest

from app.bench.asr_bench import phrases, summarise
from app.sim.voices import HELD_OUT, TUNING

from .conftest import ROOT


def test_tuning_and_held_out_voices_do_not_overlap():
    assert not set(TUNING) & set(HELD_OUT) and len(HELD_OUT) >= 3


def test_phrases_are_labelled_by_what_they_mean(cell):
    labelled = {p.text: p for p in phrases(cell)}
    assert labelled["hand me the screwdriver"].intent == ("give", "screwdriver", None, None)
    assert labelled["pick the bolt and put it in the left area"].intent == ("pick", "bolt", None, None)
    assert labelled["no no stop"].intent == ("stop", None, None, None)
    assert all(p.intent == (None, None, None, None) for p in labelled.values() if p.kind == "out of grammar")
    assert labelled["could you take a break"].kind == "out of grammar"


def _row(said, kind, meant, got, split="held out", spotted=(), condition="clean"):
    return {"said": said, "kind": kind, "meant": meant, "voice": "v", "split": split, "condition": condition,
            "seconds": 2.0, "stop_s": 0.1, "spotted": list(spotted), "stop_latency_s": 0.1 if spotted else None,
            "engines": {"e": {"heard": said, "intent": got, "recognised": got, "s": 0.5, "unsure": False}}}  # fmt: skip


def test_the_summary_counts_right_wrong_and_motions_from_chatter():
    none = (None, None, None, None)
    pick = ("pick", "big_bolt", None, None)
    rows = [_row("pick the big bolt", "command", pick, pick), _row("pick the big bolt", "command", pick, none),
            _row("pick the big bolt", "command", pick, ("give", None, None, None), split="tuning"),
            _row("stop", "stop alone", ("stop", None, None, None), ("stop", None, None, None), spotted=["stop"]),
            _row("take a break", "out of grammar", none, ("pick", None, None, None)),
            _row("white noise", "sound", none, none, spotted=["stop"])]  # fmt: skip
    out = summarise(rows, ["e"], [])
    e = out["engines"]["e"]
    assert e["intents_right"] == 0.5 and e["wrong_intent"] == 0.25  # 2 of 4 right; 1 of 4 another intent
    assert e["intents_right_held_out"] == round(2 / 3, 4) and e["intents_right_tuning"] == 0.0
    assert e["motion_from_other"] == 1 and e["false_commands"][0]["input"] == "take a break"
    # the command heard as another motion is named by its input, with what it meant and became
    assert [(f["input"], f["meant"], f["command"]) for f in e["false_motions"]] == [("pick the big bolt", "pick",
                                                                                     "give")]  # fmt: skip
    stop = out["stop_detector"]
    assert stop["recall"] == 1.0 and stop["false_stops"] == 1
    assert stop["false_stops_per_hour"] == round(1 / 10.0 * 3600, 1)  # one in the 10 s of the other five clips


@pytest.mark.slow
def test_the_bench_runs_end_to_end_and_refuses_an_unknown_engine():
    result = subprocess.run([sys.executable, "-m", "app", "bench", "asr", "--quick", "--engines", "sphinx", "--json"],
                            cwd=ROOT, capture_output=True, text=True, timeout=600)  # fmt: skip
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    e = out["engines"]["sphinx"]
    assert e["intents_right_held_out"] is not None and e["intents_right_tuning"] is not None
    assert set(e["by_condition"]) >= {"clean", "20 dB", "10 dB"} and out["stop_detector"]["recall"] is not None
    live = e["microphone_path"]  # the live path, timed on commands played into a recorded microphone
    assert {m: live[m]["clips"] for m in ("drafts", "waiting")} == {"drafts": 4, "waiting": 4}
    assert live["drafts"]["unheard"] < 4 and e["end_of_speech_to_intent_s"] == live["drafts"]["median_s"]
    bad = subprocess.run([sys.executable, "-m", "app", "bench", "asr", "--engines", "vosk"], cwd=ROOT,
                         capture_output=True, text=True)  # fmt: skip
    assert bad.returncode == 2 and "vosk" in bad.stderr and "Traceback" not in bad.stderr
