"""A lift where the join would cut through a letter (handwriting/crossing.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dmpjoin.handwriting.builtin import builtin_letters
from dmpjoin.handwriting.crossing import crossings, join_crosses, likely_path
from dmpjoin.handwriting.userset import learn_letters
from dmpjoin.handwriting.writer import write_traced

STUDIO = Path(__file__).parent / "data" / "studio-recorded" / "letters"


def test_crossings_counts_the_ink_cut_across_and_not_the_ink_run_along() -> None:
    start, end = np.array([0.0, -1.0]), np.array([0.0, 1.0])
    assert crossings(start, end, np.array([[-1.0, 0.0], [1.0, 0.0]])) == 1
    zigzag = np.array([[-1.0, -0.5], [1.0, -0.4], [-1.0, 0.3], [1.0, 0.4]])
    assert crossings(start, end, zigzag) == 3
    along = np.array([[0.0, -0.5], [0.01, 0.5]])  # half a degree off the chord
    assert crossings(start, end, along) == 0
    assert crossings(start, end, np.array([[0.5, -1.0], [0.5, 1.0]])) == 0  # beside it
    assert crossings(start, end, np.array([[-1.0, 2.0], [1.0, 2.0]])) == 0  # beyond its end
    assert crossings(start, end, np.array([[0.3, 0.0]])) == 0  # a dot has no segment


def _bowl(end_angle: float) -> np.ndarray:
    """A bowl of radius 0.5 about (0.5, 0.5), drawn clockwise from its left to ``end_angle``."""
    angle = np.linspace(np.pi, end_angle, 200)
    return np.column_stack([0.5 + 0.5 * np.cos(angle), 0.5 + 0.5 * np.sin(angle)])


def test_a_join_from_inside_a_bowl_across_it_lifts_and_one_from_its_foot_joins() -> None:
    stem = np.column_stack([np.zeros(50), np.linspace(1.5, 0.0, 50)])  # the next letter
    inside = np.concatenate([_bowl(-np.pi - 0.2), [[0.25, 0.45]]])  # ends in the bowl
    assert join_crosses(inside, stem, np.array([1.6, 0.0]), 1.0)
    foot = _bowl(-np.pi / 2 - 2 * np.pi + 0.3)[:150]  # round to the foot, heading right
    assert not join_crosses(foot, stem, np.array([1.6, 0.0]), 1.0)


def test_a_join_across_a_bowl_drawn_apart_lifts_and_one_across_a_bar_joins() -> None:
    """A print ``p`` written as its stem (down to the foot of the descender), then its
    bowl as a stroke of its own: the join from the foot up to the next letter cuts the
    bowl, and lifts. A ``t``'s bar, straight, is drawn across the join (crossing.BOWL_TURN),
    as a person crosses a joined ``t``; so is a dot."""
    stem = np.column_stack([np.zeros(60), np.linspace(1.0, -0.5, 60)])
    bowl = 0.5 * _bowl(-np.pi - 0.3) * [1.6, 1.9] + [0.0, 0.05]  # right of the stem
    entry = np.column_stack([np.linspace(0.0, 0.4, 30), np.full(30, 0.9)])  # enters at the top
    offset = np.array([1.2, 0.0])
    assert crossings(stem[-1], entry[0] + offset, bowl) > 0
    assert not join_crosses(stem, entry, offset, 1.0)  # the main strokes alone: joined
    assert join_crosses(stem, entry, offset, 1.0, exit_extras=(bowl,))
    bar = np.column_stack([np.linspace(-0.4, 1.4, 40), np.full(40, 0.3)])
    assert crossings(stem[-1], entry[0] + offset, bar) > 0
    assert not join_crosses(stem, entry, offset, 1.0, exit_extras=(bar,))
    dot = np.array([[0.6, 0.2], [0.61, 0.21]])
    assert not join_crosses(stem, entry, offset, 1.0, exit_extras=(dot,), entry_extras=(dot,))


def test_recorded_ps_lift_where_the_join_would_cut_their_bowl(studio) -> None:
    """The studio set's ``p`` is its stem and then its bowl: ``p`` to ``l`` in "people"
    and ``p`` to ``p`` in "apple" lifted only once the bowl counted, and the first ``p``
    to ``e`` of "people" once the connector's likely curve did (the chord passes below
    the bowl); ``l e`` stays joined, and ``t t l e`` in "little" (the t's bar is drawn
    across the join)."""
    for word, lifts, joined in (
        ("people", ((0, 1), (3, 4)), [4, 5]),
        ("apple", ((1, 2),), [3, 4]),
        ("little", (), [2, 3, 4, 5]),
    ):
        _, trace = write_traced(word, studio)
        runs = [[i for i in pieces if i >= 0] for pieces in trace.pieces]
        for lift in lifts:
            assert not any(set(lift) <= set(run) for run in runs), (word, lift, runs)
        assert any(set(joined) <= set(run) for run in runs), (word, runs)


def test_the_likely_path_leaves_along_the_chord_and_arrives_as_the_letter_starts() -> None:
    start, end = np.array([0.0, -0.5]), np.array([2.0, 0.5])
    entry = end + np.column_stack([np.linspace(0.0, 0.5, 20), np.zeros(20)])  # heads right
    path = likely_path(start, end, entry, 1.0)
    assert path[0] == pytest.approx(start) and path[-1] == pytest.approx(end)
    chord = (end - start) / np.linalg.norm(end - start)
    first = (path[1] - path[0]) / np.linalg.norm(path[1] - path[0])
    last = (path[-1] - path[-2]) / np.linalg.norm(path[-1] - path[-2])
    assert first @ chord > 0.99
    assert last @ np.array([1.0, 0.0]) > 0.99
    # it bulges to the side the entry's direction turns it, off the chord
    rel = path - start
    side = chord[0] * rel[:, 1] - chord[1] * rel[:, 0]
    assert side.max() > 0.05 and side.min() > -1e-9


@pytest.fixture(scope="module")
def studio():
    return learn_letters(STUDIO, extend=False)


def test_recorded_print_letters_lift_where_the_join_would_cross_them(studio) -> None:
    """The studio set's `p` ends inside its bowl, and its `o` starts at the top right of
    its bowl: the join from `p` to `s` and the one from `l` to `o` would draw through
    them, so the pen lifts there, while `u m p` and `h e l l` stay joined."""
    for word, lift, joined in (("jumps", (3, 4), [1, 2, 3]), ("hello", (3, 4), [0, 1, 2, 3])):
        _, trace = write_traced(word, studio)
        runs = [[i for i in pieces if i >= 0] for pieces in trace.pieces]
        assert not any(set(lift) <= set(run) for run in runs), (word, runs)
        assert joined in runs, (word, runs)


def test_the_builtin_font_has_no_join_that_crosses_its_letters() -> None:
    """Every pair of built-in letters joins as before: each word is one run."""
    letters = builtin_letters()
    for word in ("minimum", "jumps", "people", "garden", "queen"):
        _, trace = write_traced(word, letters)
        joined = [pieces for pieces in trace.pieces if len([i for i in pieces if i >= 0]) > 1]
        assert len(joined) == 1 and [i for i in joined[0] if i >= 0] == list(range(len(word)))
