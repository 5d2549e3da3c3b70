import pytest

from modalities.detection import Detection, DetectionFilter, DetectionFilterParams


def det(cls, oid, x, y, score=0.9, stamp=10.0):
    return Detection(cls, oid, (x, y, 0.0), score, stamp)


def test_reference_defaults():
    p = DetectionFilterParams()
    assert (p.x_range_m, p.y_range_m, p.max_age_s, p.merge_radius_m) == ((0.30, 0.75), (-0.35, 0.35), 1.0, 0.03)


def test_keeps_accepted_fresh_detections_inside_the_workspace():
    f = DetectionFilter(DetectionFilterParams(accepted_classes=frozenset({"big_bolt", "small_bolt"})))
    kept = f(
        [
            det("big_bolt", "a", 0.5, 0.0),
            det("pipe", "b", 0.5, 0.1),  # class not accepted
            det("big_bolt", "c", 0.8, 0.0),  # outside x
            det("big_bolt", "d", 0.5, -0.4),  # outside y
            det("small_bolt", "e", 0.4, 0.2, stamp=8.9),  # 1.1 s old
            det("small_bolt", "f", 0.4, 0.2, stamp=9.0),  # exactly 1 s old
            det("small_bolt", "g", 0.4, 0.2, stamp=10.5),  # from the future
        ],
        now=10.0,
    )
    assert [d.instance_id for d in kept] == ["a", "f"]


def test_same_class_detections_within_3_cm_are_merged():
    f = DetectionFilter()
    kept = f(
        [
            det("big_bolt", "a", 0.50, 0.00, score=0.7),
            det("big_bolt", "b", 0.52, 0.00, score=0.95, stamp=9.5),
            det("small_bolt", "c", 0.51, 0.00),  # another class at the same spot stays
            det("big_bolt", "d", 0.60, 0.00),
        ],
        now=10.0,
    )
    assert [(d.instance_id, d.class_id) for d in kept] == [("b", "big_bolt"), ("c", "small_bolt"), ("d", "big_bolt")]
    merged = kept[0]
    assert merged.p_workplane == pytest.approx((0.51, 0.0, 0.0))
    assert (merged.score, merged.stamp) == (0.95, 10.0)


def test_a_class_given_in_too_few_of_an_instances_recent_sightings_is_not_a_target():
    f = DetectionFilter(DetectionFilterParams(class_window_s=2.0, class_agreement=0.8))
    for i in range(20):  # 2 s at 10 Hz: the bolt hole called a big bolt in 3 frames of 20
        cls = "big_bolt" if i in (5, 11, 17) else "bolt_hole"
        f.observe([det(cls, "h1", 0.5, 0.0, stamp=i * 0.1), det("pipe", "p1", 0.6, 0.1, stamp=i * 0.1)])
    now = 1.9
    assert f([det("big_bolt", "h1", 0.5, 0.0, stamp=now)], now) == []  # the flicker: never a graspable bolt
    assert [d.class_id for d in f([det("bolt_hole", "h1", 0.5, 0.0, stamp=now)], now)] == ["bolt_hole"]  # 85 %
    assert len(f([det("pipe", "p1", 0.6, 0.1, stamp=now)], now)) == 1
    for i in range(20, 45):  # 2.5 s more of steady bolt-hole frames: the flicker is forgotten
        f.observe([det("bolt_hole", "h1", 0.5, 0.0, stamp=i * 0.1)])
    assert f.agreement(det("bolt_hole", "h1", 0.5, 0.0)) == 1.0 and "p1" not in f._sightings


def test_class_votes_come_from_the_cell_file_and_are_checked(tmp_path):
    from modalities.schema import ConfigError, load_yaml

    for bad in ("class_agreement: 0.4", "class_agreement: 1.5", "class_window: 0"):
        path = tmp_path / "d.yaml"
        path.write_text(bad + "\n")
        with pytest.raises(ConfigError, match=bad.split(":")[0]):
            DetectionFilterParams.from_section(load_yaml(path), ["pipe"])
    path.write_text("class_window: 3.0\nclass_agreement: 0.9\n")
    p = DetectionFilterParams.from_section(load_yaml(path), ["pipe"])
    assert (p.class_window_s, p.class_agreement) == (3.0, 0.9)


def test_an_instance_seen_in_one_detector_run_is_not_yet_an_object():
    """Found by the soak (seed 8117, session 1899): a ghost seen in one frame, at a small bolt,
    classed as an allen key, was handed over as the tool asked for."""
    f = DetectionFilter(DetectionFilterParams(max_age_s=5.0))
    bolt = [det("big_bolt", "bb1", 0.5, 0.0, stamp=0.0)]
    f.observe(bolt, 0.0)
    assert f(bolt, 0.0) == bolt  # a cell just started: what its first run sees is there
    for i in range(1, 10):
        ghost = [det("allen_key", "ghost", 0.6, 0.1, stamp=i * 0.1)] if i == 9 else []
        f.observe([det("big_bolt", "bb1", 0.5, 0.0, stamp=i * 0.1), *ghost], i * 0.1)
    seen = [det("big_bolt", "bb1", 0.5, 0.0, stamp=0.9), det("allen_key", "ghost", 0.6, 0.1, stamp=0.9)]
    assert [d.instance_id for d in f(seen, 0.9)] == ["bb1"]
    assert f.dropped_because(seen[1], 0.9) == "was seen in 1 of the last 1 detector runs: not yet an object"
    f.observe(seen, 1.0)  # seen again: an object now
    assert [d.instance_id for d in f(seen, 1.0)] == ["bb1", "ghost"]
    for i in range(11, 20):  # the same id now and then (one ghost id at random spots): never an object
        f.observe([det("big_bolt", "bb1", 0.5, 0.0, stamp=i * 0.1)], i * 0.1)
    f.observe(seen, 2.0)
    assert "of the last" in (f.dropped_because(seen[1], 2.0) or "") and f.dropped_because(seen[0], 2.0) is None
