"""Assignment balance, and answers that survive `kill -9` of the real server process."""

import os
import signal
from collections import Counter

import numpy as np

from sp_drake.study.assign import balanced_assignment
from sp_drake.study.store import Store
from tests.study.conftest import make_tiny_study, serve_in_process, stop_served
from tests.study.web_client import post_answer, request, start_participant


def test_balanced_assignment_takes_the_least_assigned_items():
    items = [f"i{k}" for k in range(6)]
    counts = {"i0": 2, "i1": 1, "i2": 2, "i3": 0, "i4": 1, "i5": 2}
    chosen = balanced_assignment(items, counts, 3, np.random.default_rng(0))
    assert sorted(chosen) == ["i1", "i3", "i4"]


def test_every_image_gets_about_the_same_number_of_participants(tmp_path):
    study = make_tiny_study(tmp_path / "s", images=10, per_participant=3)
    store = Store(study)
    pids = [store.start_participant() for _ in range(7)]
    for pid in pids:
        mine = store.assigned(pid)
        assert len(mine) == 3 == len(set(mine))  # nobody sees an image twice
    counts = Counter(item for pid in pids for item in store.assigned(pid))
    assert set(counts) == set(study.items)  # 21 slots over 10 images: all covered
    assert max(counts.values()) - min(counts.values()) <= 1


def test_the_same_seed_assigns_the_same_items(tmp_path):
    first = Store(make_tiny_study(tmp_path / "a", images=10, per_participant=4))
    second = Store(make_tiny_study(tmp_path / "b", images=10, per_participant=4))
    assert [first.assigned(first.start_participant()) for _ in range(3)] == \
           [second.assigned(second.start_participant()) for _ in range(3)]


def test_kill_9_loses_no_acknowledged_answer_and_the_participant_resumes(tmp_path):
    study = make_tiny_study(tmp_path / "s", images=6, per_participant=4)
    proc, base = serve_in_process(study.root)
    try:
        pid = start_participant(base)
        items = Store(study).assigned(pid)
        acknowledged = []
        for item, ranking in zip(items[:2], (["A", "B", "C"], ["C", "B", "A"])):
            assert post_answer(base, pid, item, ranking)[0] == 200
            acknowledged.append((item, tuple(ranking)))
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        proc.kill()
        proc.stdout.close()
    # After the crash, what was acknowledged is on disk...
    assert [(a.item, a.ranking) for a in Store(study).answers()] == acknowledged
    proc, base = serve_in_process(study.root)
    try:
        # ...and the participant's link resumes at their third image.
        status, _, html = request(f"{base}/p/{pid}")
        assert status == 200 and "Photo 3 of 4" in html and f"/media/{items[2]}/" in html
        for item in items[2:]:
            assert post_answer(base, pid, item, ["B", "A", "C"])[0] == 200
        assert 'id="done"' in request(f"{base}/p/{pid}")[2]
    finally:
        assert stop_served(proc) == 0  # Ctrl-C: a clean stop
    assert len(Store(study).answers()) == 4


def test_concurrent_writers_lose_nothing(tmp_path):
    """Several participants answering at once through the threaded server: every answer
    stored once."""
    import threading

    from sp_drake.study.server import StudyServer

    study = make_tiny_study(tmp_path / "s", images=12, per_participant=6)
    srv = StudyServer(study.root, port=0)
    thread = threading.Thread(target=srv.serve_forever, daemon=True)
    thread.start()
    try:
        pids = [start_participant(srv.url) for _ in range(6)]
        store = Store(study)

        def answer_all(pid):
            for item in store.assigned(pid):
                assert post_answer(srv.url, pid, item, ["A", "C", "B"])[0] == 200

        workers = [threading.Thread(target=answer_all, args=(p,)) for p in pids]
        for w in workers:
            w.start()
        for w in workers:
            w.join(timeout=30)
    finally:
        srv.shutdown()
    answers = Store(study).answers()
    assert len(answers) == 36 == len({(a.participant, a.item) for a in answers})
    assert Store(study).progress()["finished"] == 6
