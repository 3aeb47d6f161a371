"""Scoring of the labelled-clip report: matching events to expected gestures (no tracking)."""

from gestures.evaluate import ClipResult, summary


def result(events, truth, kind="synthetic"):
    r = ClipResult("c", kind, 90, 90, events, truth, 10.0)
    r.score()
    return r


def test_matching_window_and_latency():
    r = result([(1.2, "wave"), (3.0, "wave")], [("wave", 0.3)])
    assert r.matched == [("wave", 0.3, 1.2 - 0.3)] and r.false == [(3.0, "wave")] and not r.ok
    late = result([(3.5, "wave")], [("wave", 0.3)])  # beyond onset + 2.5 s: a miss and a false event
    assert late.missed == [("wave", 0.3)] and late.false == [(3.5, "wave")]
    wrong_kind = result([(1.0, "push")], [("wave", 0.3)])
    assert wrong_kind.missed and wrong_kind.false


def test_summary_counts():
    rs = [result([(1.0, "wave")], [("wave", 0.3)]),
          result([(0.9, "push")], [("push", 0.6)]),
          result([(2.0, "push")], [], kind="negative"),
          result([], [("wave", 0.3)]),
          result([(1.0, "wave")], None, kind="unlabelled")]  # unlabelled clips are not scored
    s = summary(rs)
    assert (s["wave"]["tp"], s["wave"]["fp"], s["wave"]["fn"]) == (1, 0, 1)
    assert (s["push"]["tp"], s["push"]["fp"], s["push"]["fn"]) == (1, 1, 0)
    assert s["wave"]["recall"] == 0.5 and s["push"]["precision"] == 0.5
    assert abs(s["push"]["latency_mean_s"] - 0.3) < 1e-9
