"""The study's figures on hand-made rankings, where the right answer is known."""

import itertools

import numpy as np
import pytest

from sp_drake.study import stats

METHODS = ["a", "b", "c"]


def answers_from(rankings_per_participant):
    return [(p, f"item{i}", tuple(r)) for p, rankings in rankings_per_participant.items()
            for i, r in enumerate(rankings)]


def test_a_method_always_ranked_first_gets_100_percent():
    answers = answers_from({"p1": ["abc", "acb"], "p2": ["abc", "acb", "abc"]})
    best = stats.ranked_best(answers, METHODS, seed=0, n_resamples=200)
    assert best["a"] == {"share": 1.0, "ci95": [1.0, 1.0]}
    assert best["b"]["share"] == 0.0 and best["c"]["share"] == 0.0
    assert stats.mean_ranks(answers, METHODS)["a"] == 1.0
    wins = stats.win_matrix(answers, METHODS)
    assert wins[0][1] == wins[0][2] == 1.0 and wins[1][0] == 0.0 and wins[0][0] is None
    assert wins[1][2] == pytest.approx(3 / 5) and wins[2][1] == pytest.approx(2 / 5)
    worth = stats.plackett_luce(answers, METHODS)
    assert worth["a"] > 0.5 > worth["b"] and sum(worth.values()) == pytest.approx(1.0)


def test_ranked_best_interval_resamples_participants():
    # p1 always picks a, p2 always b: the interval spans from all-b to all-a.
    answers = answers_from({"p1": ["abc"] * 4, "p2": ["bac"] * 4})
    best = stats.ranked_best(answers, METHODS, seed=1, n_resamples=2000)
    assert best["a"]["share"] == 0.5
    assert best["a"]["ci95"] == [0.0, 1.0]
    assert best["c"]["ci95"] == [0.0, 0.0]


def test_no_answers_gives_no_figures():
    assert stats.ranked_best([], METHODS)["a"] == {"share": None, "ci95": None}
    assert stats.mean_ranks([], METHODS)["a"] is None
    assert stats.win_matrix([], METHODS)[0][1] is None
    assert stats.plackett_luce([], METHODS)["a"] is None
    assert stats.kendalls_w([], METHODS) == {"per_image": None, "images": 0, "overall": None}


def test_kendalls_w_is_one_when_all_agree_and_zero_when_opposed():
    same = [("p1", "x", ("a", "b", "c")), ("p2", "x", ("a", "b", "c"))]
    assert stats.kendalls_w(same, METHODS) == {"per_image": 1.0, "images": 1, "overall": 1.0}
    # All six orders of one image: every method has the same rank sum.
    every_order = [(f"p{i}", "x", r) for i, r in enumerate(itertools.permutations("abc"))]
    assert stats.kendalls_w(every_order, METHODS)["per_image"] == pytest.approx(0.0)
    # Two raters exactly reversed on three items: rank sums 4, 4, 4 -> W = 0.
    reversed_pair = [("p1", "y", ("a", "b", "c")), ("p2", "y", ("c", "b", "a"))]
    assert stats.kendalls_w(reversed_pair, METHODS)["per_image"] == pytest.approx(0.0)
    # Images with one answer only are left out of the per-image mean.
    assert stats.kendalls_w(same + [("p3", "z", ("c", "b", "a"))], METHODS)["images"] == 1


def test_plackett_luce_recovers_the_worths_it_was_sampled_from():
    true = np.array([0.6, 0.3, 0.1])
    rng = np.random.default_rng(3)
    answers = []
    for n in range(3000):
        left, order = list(range(3)), []
        while left:
            p = true[left] / true[left].sum()
            order.append(left.pop(rng.choice(len(left), p=p)))
        answers.append((f"p{n % 50}", f"i{n}", tuple(METHODS[k] for k in order)))
    worth = stats.plackett_luce(answers, METHODS)
    assert [worth[m] for m in METHODS] == pytest.approx(true, abs=0.03)
