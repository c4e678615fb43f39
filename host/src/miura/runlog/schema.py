"""The run log's schema as forward migrations, keyed by ``PRAGMA user_version``.

Migration k (1-based) takes a database from user_version k-1 to k. A database is only ever moved
forward, each migration in its own transaction; one whose user_version is above ``VERSION`` was
written by a newer host and is refused untouched (``SchemaTooNew``).
"""

from __future__ import annotations

import sqlite3

MIGRATIONS: tuple[str, ...] = (
    # 1: runs and their samples.
    """
    CREATE TABLE runs (
        id INTEGER PRIMARY KEY,
        kind TEXT NOT NULL,
        params TEXT NOT NULL,                -- JSON object: the trial's parameters
        status TEXT NOT NULL CHECK (status IN ('running', 'done', 'aborted')),
        started_at REAL NOT NULL,            -- Unix time, s
        ended_at REAL,
        host_version TEXT NOT NULL,
        hello TEXT,                          -- JSON: the controller's hello reply
        link TEXT,                           -- the link URL (--port / --can)
        design_text TEXT,
        design_sha256 TEXT,
        rig_text TEXT,
        seed INTEGER,
        tip_source TEXT,
        note TEXT,
        pid INTEGER                          -- the process that owns a 'running' run
    );
    CREATE TABLE samples (
        run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
        idx INTEGER NOT NULL CHECK (idx >= 0),
        target TEXT NOT NULL,                -- JSON: what was commanded
        status TEXT,                         -- JSON: the controller's status at the measurement
        measured TEXT NOT NULL,              -- JSON: the measured tip or the judgement
        t_start REAL NOT NULL,               -- Unix time, s
        t_end REAL NOT NULL,
        PRIMARY KEY (run_id, idx)
    );
    """,
    # 2: resumes of a run, and the path of the run's MCAP recording.
    """
    CREATE TABLE resumes (
        id INTEGER PRIMARY KEY,
        run_id INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
        at REAL NOT NULL,
        from_idx INTEGER NOT NULL,
        link TEXT,
        hello TEXT,
        pid INTEGER
    );
    ALTER TABLE runs ADD COLUMN record_path TEXT;
    """,
    # 3: each resume's own MCAP recording.
    """
    ALTER TABLE resumes ADD COLUMN record_path TEXT;
    """,
)

VERSION = len(MIGRATIONS)


class SchemaTooNew(RuntimeError):
    """The database was written by a newer host; it is left as it is."""


def user_version(conn: sqlite3.Connection) -> int:
    return int(conn.execute("PRAGMA user_version").fetchone()[0])


def refuse_newer(conn: sqlite3.Connection, path: str) -> int:
    """The file's schema version; SchemaTooNew if a newer host wrote it."""
    have = user_version(conn)
    if have > VERSION:
        raise SchemaTooNew(f"{path}: run log schema version {have} is newer than this host's {VERSION}; "
                           "upgrade the miura package to read it (the file was not changed)")
    return have


def migrate(conn: sqlite3.Connection, path: str, upto: int = VERSION) -> int:
    """Apply the missing migrations (up to ``upto``); the resulting version.

    ``conn`` must be in autocommit mode (isolation_level None). BEGIN IMMEDIATE takes the write
    lock before the version is read again, so two processes opening a new file at once migrate it
    once between them.
    """
    have = refuse_newer(conn, path)
    while have < upto:
        conn.execute("BEGIN IMMEDIATE")
        try:
            have = refuse_newer(conn, path)
            if have >= upto:
                conn.execute("COMMIT")
                break
            for stmt in _statements(MIGRATIONS[have]):
                conn.execute(stmt)
            conn.execute(f"PRAGMA user_version = {have + 1}")
            conn.execute("COMMIT")
        except BaseException:
            conn.execute("ROLLBACK")
            raise
        have += 1
    return have


def _statements(script: str) -> list[str]:
    """The statements of a migration script (executescript would commit on its own)."""
    out, buf = [], ""
    for line in script.splitlines():
        buf += line.split("--", 1)[0] + "\n"
        if sqlite3.complete_statement(buf):
            if buf.strip():
                out.append(buf.strip())
            buf = ""
    return out
