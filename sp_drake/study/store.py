"""The answers, in SQLite: WAL journal, one transaction per answer, fsync on commit.

An answer is acknowledged only after its transaction committed with ``synchronous=FULL``,
so a killed server (even ``kill -9``) loses nothing it acknowledged. Each call opens its
own connection, so the threaded server shares no connection between threads.
"""

import json
import secrets
import sqlite3
import time
from contextlib import closing, contextmanager
from dataclasses import dataclass
from pathlib import Path

from sp_drake.errors import SPError
from sp_drake.study.assign import balanced_assignment, participant_rng
from sp_drake.study.layout import STORE_FILE, Study

SCHEMA = """
CREATE TABLE IF NOT EXISTS participants (
    id TEXT PRIMARY KEY, number INTEGER UNIQUE NOT NULL, started REAL NOT NULL,
    finished REAL);
CREATE TABLE IF NOT EXISTS assignments (
    participant TEXT NOT NULL REFERENCES participants(id), item TEXT NOT NULL,
    position INTEGER NOT NULL, PRIMARY KEY (participant, item));
CREATE TABLE IF NOT EXISTS answers (
    participant TEXT NOT NULL, item TEXT NOT NULL, ranking TEXT NOT NULL,
    answered REAL NOT NULL, PRIMARY KEY (participant, item),
    FOREIGN KEY (participant, item) REFERENCES assignments(participant, item));
"""


class AnswerError(SPError):
    """An answer the store refuses (not assigned, already answered differently)."""


@dataclass(frozen=True)
class Answer:
    participant: str
    item: str
    ranking: tuple[str, ...]  # candidate letters, most preferred first
    answered: float  # unix time


class Store:
    def __init__(self, study: Study):
        self.study = study
        self.path = Path(study.root) / STORE_FILE
        with self._connection() as db:
            db.executescript(SCHEMA)  # idempotent; executescript commits on its own

    @contextmanager
    def _connection(self):
        with closing(sqlite3.connect(self.path, timeout=30, isolation_level=None)) as db:
            db.execute("PRAGMA journal_mode=WAL")
            db.execute("PRAGMA synchronous=FULL")
            db.execute("PRAGMA foreign_keys=ON")
            yield db

    @contextmanager
    def _transaction(self):
        """BEGIN IMMEDIATE: writers queue up instead of failing halfway."""
        with self._connection() as db:
            db.execute("BEGIN IMMEDIATE")
            try:
                yield db
            except BaseException:
                db.execute("ROLLBACK")
                raise
            db.execute("COMMIT")

    def start_participant(self) -> str:
        """A new participant with their balanced share of items; returns their id."""
        with self._transaction() as db:
            number = db.execute("SELECT COALESCE(MAX(number), 0) + 1 FROM participants"
                                ).fetchone()[0]
            counts = dict(db.execute("SELECT item, COUNT(*) FROM assignments GROUP BY item"))
            items = balanced_assignment(list(self.study.items), counts,
                                        self.study.per_participant,
                                        participant_rng(self.study.seed, number))
            pid = secrets.token_urlsafe(16)
            db.execute("INSERT INTO participants (id, number, started) VALUES (?, ?, ?)",
                       (pid, number, time.time()))
            db.executemany("INSERT INTO assignments VALUES (?, ?, ?)",
                           [(pid, item, i) for i, item in enumerate(items)])
        return pid

    def assigned(self, pid: str) -> list[str] | None:
        """The participant's items in their order, or None for an unknown id."""
        with self._connection() as db:
            rows = db.execute("SELECT item FROM assignments WHERE participant = ? "
                              "ORDER BY position", (pid,)).fetchall()
        return [r[0] for r in rows] or None

    def answered(self, pid: str) -> dict[str, tuple[str, ...]]:
        with self._connection() as db:
            rows = db.execute("SELECT item, ranking FROM answers WHERE participant = ?",
                              (pid,)).fetchall()
        return {item: tuple(json.loads(ranking)) for item, ranking in rows}

    def add_answer(self, pid: str, item: str, ranking: tuple[str, ...]) -> bool:
        """Store one answer in its own transaction. True when stored now, False when the
        same answer was already stored (a resent request); AnswerError otherwise."""
        with self._transaction() as db:
            if db.execute("SELECT 1 FROM assignments WHERE participant = ? AND item = ?",
                          (pid, item)).fetchone() is None:
                raise AnswerError(f"item {item!r} is not one of this participant's items")
            row = db.execute("SELECT ranking FROM answers WHERE participant = ? AND item = ?",
                             (pid, item)).fetchone()
            if row is not None:
                if tuple(json.loads(row[0])) == tuple(ranking):
                    return False
                raise AnswerError(f"item {item!r} is already answered; an answer is final")
            db.execute("INSERT INTO answers VALUES (?, ?, ?, ?)",
                       (pid, item, json.dumps(list(ranking)), time.time()))
            db.execute("UPDATE participants SET finished = ? WHERE id = ? AND "
                       "(SELECT COUNT(*) FROM answers WHERE participant = ?) = "
                       "(SELECT COUNT(*) FROM assignments WHERE participant = ?)",
                       (time.time(), pid, pid, pid))
        return True

    def answers(self) -> list[Answer]:
        with self._connection() as db:
            rows = db.execute("SELECT participant, item, ranking, answered FROM answers "
                              "ORDER BY answered, participant, item").fetchall()
        return [Answer(p, i, tuple(json.loads(r)), t) for p, i, r, t in rows]

    def progress(self) -> dict:
        """Counts for the admin view: participants started and finished, answers, and how
        evenly the items are covered."""
        with self._connection() as db:
            started, finished = db.execute(
                "SELECT COUNT(*), COUNT(finished) FROM participants").fetchone()
            per_item = dict(db.execute("SELECT item, COUNT(*) FROM answers GROUP BY item"))
        counts = [per_item.get(item, 0) for item in self.study.items]
        return {"participants": started, "finished": finished, "answers": sum(counts),
                "answers_per_image_min": min(counts), "answers_per_image_max": max(counts)}
