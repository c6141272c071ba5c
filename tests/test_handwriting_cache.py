"""The handwriting caches under concurrent use: threads share one letter set's connectors."""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest

from dmpjoin.handwriting import LetterSet
from dmpjoin.handwriting.cache import ConnectorCache, Memo
from dmpjoin.handwriting.userset import learn_letters
from recorded import make_folder

THREADS = 8
ROUNDS = 12


@pytest.fixture(scope="module")
def hand(tmp_path_factory: pytest.TempPathFactory) -> LetterSet:
    folder = make_folder(tmp_path_factory.mktemp("hand") / "hand", "nou", samples=1)
    return learn_letters(folder)


def _ends(letters: LetterSet, rng: np.random.Generator, n: int) -> list[tuple[np.ndarray, ...]]:
    """Random junctions between the set's letters (exits to entries a bit apart)."""
    out = []
    chars = [c for c, letter in letters.letters.items() if letter.joins_left]
    for _ in range(n):
        a = letters[str(rng.choice(chars))].primitive("initial", "modified")
        b = letters[str(rng.choice(chars))].primitive("final", "modified")
        shift = np.array([letters.x_height * rng.uniform(0.3, 1.5), 0.0])
        out.append((a.goal, a.end_velocity, shift + b.start, b.start_velocity))
    return out


def test_connectors_from_many_threads_match_one_thread(hand: LetterSet) -> None:
    """8 threads ask a set with a tiny cache (entries dropped all the time) for connectors
    of both kinds; every answer equals the one a set with its own cache gives alone.
    Before the cache was locked with immutable entries this raised KeyError."""
    rng = np.random.default_rng(7)
    work = [_ends(hand, rng, 6) for _ in range(THREADS * ROUNDS)]
    # type(...): the set's own cache class, so this test also runs against older code
    shared = dataclasses.replace(hand, connector_cache=type(hand.connector_cache)(max_size=3))
    results: dict[int, list[object]] = {}
    errors: list[BaseException] = []
    start = threading.Barrier(THREADS)

    def run(worker: int) -> None:
        start.wait()
        for job in range(worker, len(work), THREADS):
            kind = ("modified", "original")[job % 2]
            try:
                results[job] = shared.connectors(work[job], kind)
            except BaseException as exc:  # collected: the assertion below names it
                errors.append(exc)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(THREADS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors, f"{len(errors)} of {len(work)} requests failed: {errors[0]!r}"
    assert len(shared.connector_cache) <= 3
    for job in range(0, len(work), 5):  # a sample of the jobs, checked alone
        alone = dataclasses.replace(hand, connector_cache=type(hand.connector_cache)())
        expected = alone.connectors(work[job], ("modified", "original")[job % 2])
        for got, want in zip(results[job], expected, strict=True):
            assert (got is None) == (want is None)
            if got is not None and want is not None:
                np.testing.assert_array_equal(got.weights, want.weights)  # type: ignore[attr-defined]


def test_connector_cache_is_bounded_and_least_recently_used_goes_first() -> None:
    cache = ConnectorCache(max_size=2)
    cache.put((1.0,), None)
    cache.put((2.0,), None)
    assert set(cache.entries([(1.0,)])) == {(1.0,)}  # used: now the newest
    cache.put((3.0,), None)
    assert set(cache.entries([(1.0,), (2.0,), (3.0,)])) == {(1.0,), (3.0,)}
    with pytest.raises(ValueError, match="max_size must be at least 1"):
        ConnectorCache(max_size=0)


def test_memo_builds_once_per_key_from_many_threads() -> None:
    memo: Memo[str, object] = Memo(max_size=2)
    built: list[str] = []
    lock = threading.Lock()
    barrier = threading.Barrier(THREADS)

    def make() -> object:
        with lock:
            built.append("x")
        return object()

    got: list[object] = []

    def run() -> None:
        barrier.wait()
        got.append(memo.get_or_make("k", make, lambda: True))

    threads = [threading.Thread(target=run) for _ in range(THREADS)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert built == ["x"] and all(g is got[0] for g in got)
    for key in "abc":
        memo.get_or_make(key, object, lambda: True)
    assert len(memo) == 2 and memo.get("a") is None
    # an entry that is no longer valid (its file gone) is made again
    first = memo.get("c")
    assert memo.get_or_make("c", object, lambda: False) is not first


def test_a_set_learned_again_keeps_the_connectors_of_the_last(hand: LetterSet) -> None:
    from dmpjoin.handwriting.cache import share_connectors

    again = dataclasses.replace(hand, connector_cache=ConnectorCache())
    assert share_connectors(again, hand).connector_cache is hand.connector_cache
    assert share_connectors(again, None) is again
    other = dataclasses.replace(again, kernel_rate=hand.kernel_rate * 2)
    assert share_connectors(other, hand).connector_cache is not hand.connector_cache


def test_joined_strokes_met_again_equal_their_plain_rollout(
    hand: LetterSet, monkeypatch: pytest.MonkeyPatch
) -> None:
    """strokejoin.JOINED: a word written again, elsewhere in the text or at another speed,
    equals the same write with every stroke joined and rolled out afresh."""
    import os

    from dmpjoin.handwriting import strokejoin, write, writer

    text = "noun on unon noun\nun noun on"
    strokejoin.JOINED.clear()
    kept = [write(text, hand), write(text, hand, speed=2.0 * writer.default_speed(hand))]
    assert sum(len(hw.strokes) for hw in kept) >= 2 * len(text.split())
    # one rollout per stroke and speed: the strokes met again were not joined again
    # (a word is one stroke, or several where its pen lifts: handwriting.crossing)
    assert len(strokejoin.JOINED) == 2 * len({s.letters for s in kept[0].strokes})
    assert len(strokejoin.JOINED) < sum(len(hw.strokes) for hw in kept)
    monkeypatch.setattr(strokejoin, "stroke_key", lambda *args: os.urandom(16))  # never met
    fresh = [write(text, hand), write(text, hand, speed=2.0 * writer.default_speed(hand))]
    for a, b in zip(kept, fresh, strict=True):
        assert len(a.strokes) == len(b.strokes)
        for s, u in zip(a.strokes, b.strokes, strict=True):
            scale = float(np.abs(u.trajectory.y).max())
            np.testing.assert_allclose(s.trajectory.t, u.trajectory.t, rtol=1e-13, atol=0)
            np.testing.assert_allclose(s.trajectory.y, u.trajectory.y, rtol=0, atol=1e-12 * scale)
            np.testing.assert_allclose(s.trajectory.yd, u.trajectory.yd, rtol=1e-12, atol=1e-9)


def test_a_retimed_primitive_is_the_validated_replacement(hand: LetterSet) -> None:
    """strokejoin.retimed checks only what changes; the reference builds it through the
    validating constructor (dataclasses.replace)."""
    from dmpjoin.errors import InvalidParameterError, NonFiniteError
    from dmpjoin.handwriting.strokejoin import retimed
    from dmpjoin.primitive import Primitive

    p = hand["n"].primitive("medial", "modified")
    assert p.start_velocity.any() and p.end_velocity.any()
    for tau in (0.3, 1.0, 2.5):
        fast = retimed(p, tau)
        reference = dataclasses.replace(
            p,
            config=dataclasses.replace(p.config, tau=tau),
            start_velocity=p.start_velocity / tau,
            end_velocity=p.end_velocity / tau,
        )
        assert isinstance(fast, Primitive) and fast == reference
        assert fast.info == reference.info and fast.names == reference.names
        assert not fast.start_velocity.flags.writeable
        np.testing.assert_array_equal(fast.rollout().y, reference.rollout().y)
    with pytest.raises(InvalidParameterError, match="tau"):
        retimed(p, -1.0)
    with np.errstate(over="ignore"), pytest.raises(NonFiniteError, match="start_velocity"):
        retimed(p, 1e-320)  # the velocities overflow
