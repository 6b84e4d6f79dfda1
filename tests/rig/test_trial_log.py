"""The trial log: durable rows, recovery of interrupted trials, and a kill -9 in the middle of a trial."""

from __future__ import annotations

import math
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from contextlib import closing

import pytest

from workbench.rig.trial_log import TrialLog


def _finish(log, tid, status="success", reason=""):
    log.finish(
        tid,
        status=status,
        reason=reason,
        message="",
        phases={"move_in": (0.0, 0.5), "coarse_z": (0.5, 12.0)},
        sim_time_s=20.0,
        wall_s=2.0,
        time_to_grip_s=14.5,
        depth_um=288.6,
        safe=True,
    )


def test_rows_events_and_phases_round_trip(tmp_path):
    with TrialLog(tmp_path / "t.sqlite") as log:
        assert log.db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert log.db.execute("PRAGMA synchronous").fetchone()[0] == 2  # FULL
        cond = {"speed_mm_s": 0.6, "concentration_per_mm2": 13.0, "adhesion": 0.2, "jitter_px": 0.3}
        tid = log.start("run1", cond, seed=3, trial=1, backend="sim")
        assert log.trials().loc[0, "status"] == "running"
        log.event(tid, 1.25, "select", "target_selected", {"x_px": 310.5, "y_px": 212.0})
        _finish(log, tid)
        row = log.trials("run1").iloc[0]
        assert (row.status, row.speed_mm_s, row.seed, row.trial, row.time_to_grip_s) == (
            "success",
            0.6,
            3,
            1,
            14.5,
        )
        log.events_many(tid, [(2.0, "truth", "world", {"message": "jaws closed on bead(s) [4]"})])
        ev = log.events(tid)
        assert list(ev["kind"]) == ["target_selected", "world"] and ev.loc[0, "t_s"] == 1.25
        assert list(ev["seq"]) == [1, 2]
        ph = log.phases(tid).set_index("phase")["duration_s"]
        assert ph["coarse_z"] == pytest.approx(11.5)
        with pytest.raises(ValueError, match="status"):
            log.finish(
                tid,
                status="running",
                reason="",
                message="",
                phases={},
                sim_time_s=0,
                wall_s=0,
                time_to_grip_s=math.nan,
                depth_um=math.nan,
                safe=True,
            )


def test_a_dead_process_s_running_trial_reads_as_aborted_and_a_live_one_is_left(tmp_path):
    path = tmp_path / "t.sqlite"
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    dead_pid = int(dead.stdout)
    with TrialLog(path) as log:
        mine = log.start("live", {}, seed=0, trial=1, backend="sim")
        other = log.start("dead", {}, seed=0, trial=1, backend="sim")
        log.db.execute("UPDATE trials SET pid=? WHERE id=?", (dead_pid, other))
    with TrialLog(path) as log:
        assert log.recovered == 1
        t = log.trials().set_index("id")
        assert (t.loc[other, "status"], t.loc[other, "reason"]) == ("aborted", "aborted")
        assert t.loc[mine, "status"] == "running"  # this process still runs it


def test_a_trial_running_on_another_host_is_left_running(tmp_path):
    path = tmp_path / "t.sqlite"
    with TrialLog(path) as log:
        away = log.start("away", {}, seed=0, trial=1, backend="sim")
        log.db.execute("UPDATE trials SET host=?, pid=? WHERE id=?", ("another-host.invalid", 1, away))
    with TrialLog(path) as log:
        assert log.recovered == 0
        assert log.trials().set_index("id").loc[away, "status"] == "running"


def test_the_switch_to_wal_is_retried_while_another_process_holds_the_log(tmp_path):
    import sqlite3

    import workbench.rig.trial_log as trial_log

    calls = []

    class Flaky:
        """A connection whose first WAL switches fail as SQLite's can under a concurrent creation:
        once refused as locked, once left in the old mode."""

        def __init__(self, db):
            self.db = db

        def execute(self, sql, *args):
            if sql == "PRAGMA journal_mode=WAL" and len(calls) < 2:
                calls.append(sql)
                if len(calls) == 1:
                    raise sqlite3.OperationalError("database is locked")
                return self.db.execute("PRAGMA journal_mode")  # the old mode, 'delete'
            return self.db.execute(sql, *args)

    db = sqlite3.connect(tmp_path / "t.sqlite", isolation_level=None)
    trial_log._set_wal(Flaky(db))
    assert len(calls) == 2
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    db.close()


CHILD = textwrap.dedent(
    """
    import sys
    import numpy as np
    from workbench.rig.sim import WorldSpec, make_sim_rig
    from workbench.rig.trial_log import TrialLog
    from workbench.rig.trials import Condition, run_trials

    def make(cond, ss):
        return make_sim_rig(WorldSpec(speed_mm_s=cond.speed_mm_s), seed=ss)

    log = TrialLog(sys.argv[1])
    orig = log.finish
    def finish(tid, **kw):
        orig(tid, **kw)
        print("finished", tid, flush=True)
    log.finish = finish
    run_trials([Condition(seed=4)], 5, make, log, progress=False)
    """
)


def test_kill_9_mid_trial_loses_no_completed_trial(tmp_path):
    path = tmp_path / "trials.sqlite"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(path)], stdout=subprocess.PIPE, text=True)
    try:
        line = child.stdout.readline()  # the first trial is complete on disk
        assert line.startswith("finished"), line
        deadline = time.monotonic() + 60
        # wait until the second trial is under way (its row says running and it has logged events)
        while time.monotonic() < deadline:
            with closing(sqlite3.connect(path)) as db:
                n = db.execute(
                    "SELECT COUNT(*) FROM events e JOIN trials t ON e.trial_id = t.id "
                    "WHERE t.status = 'running' AND e.kind = 'template'"
                ).fetchone()[0]
            if n:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the second trial never got under way")
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait(timeout=30)
        child.stdout.close()
    assert child.returncode == -signal.SIGKILL
    with TrialLog(path) as log:
        t = log.trials()
        assert log.recovered == 1
        done = t[t["status"].isin(["success", "failed"])]
        assert len(done) >= 1 and done["ended_utc"].notna().all()
        assert len(log.phases(int(done.iloc[0]["id"]))) >= 2  # its phase timings survived
        killed = t[~t["status"].isin(["success", "failed"])]
        assert list(killed["status"]) == ["aborted"] and list(killed["reason"]) == ["aborted"]
        assert len(log.events(int(killed.iloc[0]["id"]))) > 0  # events up to the kill are kept
        assert (t["status"] != "running").all()
