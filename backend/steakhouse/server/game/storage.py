"""The game loop's database work, synchronous (the manager runs it with asyncio.to_thread).

Who may open a trial's socket, what a trial needs to run, writing batches of tick rows with the
resume point, ending a trial with its metrics, rebuilding a trial after a restart, and the
crash recovery at startup. Every function is one short transaction.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from sqlalchemy import select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from steakhouse.domain.state import state_digest
from steakhouse.server.game.connection import CLOSE_CONFLICT, CLOSE_FORBIDDEN, CLOSE_NOT_FOUND, CLOSE_UNAUTHORIZED
from steakhouse.server.game.metrics import participant_summary, trial_metrics
from steakhouse.server.game.planner_pool import PolicySpec
from steakhouse.server.game.quarantine import Quarantine, is_data_error
from steakhouse.server.game.trial_runner import TrialRunner
from steakhouse.server.game.trial_time import PauseLog
from steakhouse.server.services import flow
from steakhouse.server.services.auth import authorize_trial
from steakhouse.server.services.catalog import config_of
from steakhouse.server.services.trial_params import TrialRuntime, trial_runtime
from steakhouse.server.settings import Settings
from steakhouse.sim.replay import replay
from steakhouse.store import leases
from steakhouse.store import studies as study_store
from steakhouse.store import trials as trial_store
from steakhouse.store.db import Database
from steakhouse.store.leases import Lease
from steakhouse.store.models import Participant, Trial

log = logging.getLogger(__name__)

MAX_EVENTS = 200_000  # above the largest horizon a study config allows


class TrialUnavailable(Exception):
    """The socket cannot play this trial: `code` goes to the client, then `close_code`."""

    def __init__(self, code: str, message: str, close_code: int) -> None:
        super().__init__(message)
        self.code, self.message, self.close_code = code, message, close_code


@dataclass(frozen=True, slots=True)
class Resumed:
    """A trial rebuilt from the database: where the game is, how long it ran, its pauses."""

    runner: TrialRunner
    elapsed_s: float
    pauses: PauseLog


@dataclass(frozen=True, slots=True)
class Write:
    """One trial's part of a flush: new tick rows, and the resume point after them."""

    trial_id: str
    rows: list[dict[str, Any]]
    snapshot: dict[str, Any]
    last_tick: int
    lease: Lease  # the writer's: the write is refused when it is no longer the trial's current one
    status: str | None = None  # a status change to record with them


def trial_end_message(
    trial_id: str, status: str, tick: int, summary: dict[str, Any], progress: flow.Progress
) -> dict[str, Any]:
    """The participant's `trial_end`: their team's result and their next step (no planner)."""
    return {
        "type": "trial_end",
        "trial_id": trial_id,
        "status": status,
        "tick": tick,
        "summary": summary,
        "next": {"step": progress.step, "trial_id": progress.trial_id},
    }


class TrialStorage:
    def __init__(self, db: Database, settings: Settings, planner_names: Sequence[str]) -> None:
        self.db, self.settings, self.planner_names = db, settings, tuple(planner_names)
        self.quarantine = Quarantine(settings.data_dir / "quarantine")

    # -- sockets -------------------------------------------------------------------------------
    def authorize(self, trial_id: str, token: str | None) -> TrialRuntime:
        """The trial's runtime if `token` owns it and it is the participant's current step (or it
        is over, to be told so); else TrialUnavailable."""
        if not token:
            raise TrialUnavailable("unauthorized", "missing ?token=", CLOSE_UNAUTHORIZED)
        with self.db.session() as session:
            trial = authorize_trial(session, trial_id=trial_id, token=token)
            if trial is None:  # unknown trial or another participant's: the same answer
                raise TrialUnavailable("forbidden", "this token does not own that trial", CLOSE_FORBIDDEN)
            if trial.status not in trial_store.FINISHED:
                participant: Participant = trial.participant
                if participant.consented_at is None:
                    raise TrialUnavailable("consent_required", "consent first", CLOSE_CONFLICT)
                progress = flow.progress(session, participant=participant)
                if progress.step != "trial" or progress.trial_id != trial_id:
                    raise TrialUnavailable(
                        "not_current_trial",
                        f"this is not the participant's current step (next: {progress.step})",
                        CLOSE_CONFLICT,
                    )
            runtime = trial_runtime(session, trial_id=trial_id, tick_hz_override=self.settings.tick_hz)
            if runtime is None:
                raise TrialUnavailable("not_found", "no such trial", CLOSE_NOT_FOUND)
            return runtime

    def stored_trial_end(self, trial_id: str) -> dict[str, Any]:
        """`trial_end` again, for a socket opened on a trial that is already over."""
        with self.db.session() as session:
            trial = trial_store.get_trial(session, trial_id=trial_id)
            assert trial is not None
            last = trial.last_state or {}
            orders = int((last.get("state") or {}).get("orders", 0))
            summary = participant_summary(trial.metrics or {}, orders=orders)
            progress = flow.progress(session, participant=trial.participant)
            return trial_end_message(trial_id, trial.status, trial.last_tick or 0, summary, progress)

    def trial_status(self, trial_id: str) -> tuple[str, int | None] | None:
        with self.db.session() as session:
            trial = trial_store.get_trial(session, trial_id=trial_id)
            return None if trial is None else (trial.status, trial.last_tick)

    # -- startup -------------------------------------------------------------------------------
    def known_specs(self) -> tuple[PolicySpec, ...]:
        """The robot of every condition (and practice) of every current study, to warm up."""
        specs: set[PolicySpec] = set()
        with self.db.session() as session:
            for study in study_store.list_studies(session):
                version = study_store.current_version(session, study_id=study.id)
                if version is None:
                    continue
                config = config_of(version)
                cells = [(c.planner, c.layout) for c in config.conditions]
                if config.practice is not None:
                    cells.append((config.practice.planner, config.practice.layout))
                for planner, layout in cells:
                    if planner not in self.planner_names:
                        continue  # refused at startup; nothing to warm up
                    specs.add(
                        PolicySpec.of(
                            layout=layout,
                            layouts_dir=self.settings.layouts_dir,
                            fov_degrees=config.fov_degrees,
                            kb_delay=config.kb_delay,
                            planner=planner,
                            params=config.planner_params(planner),
                        )
                    )
        return tuple(sorted(specs, key=lambda s: (s.layout, s.planner, s.params_json)))

    # -- leases (store/leases.py) ----------------------------------------------------------
    def acquire(self, trial_id: str, owner: str) -> tuple[Lease, str]:
        """Take the trial's lease (LeaseHeld when a live instance runs it); with its status as
        stored now, under the lease."""
        with self.db.session() as session:
            lease = leases.acquire(session, trial_id=trial_id, owner=owner, now=time.time())
            status = session.scalar(select(Trial.status).where(Trial.id == trial_id))
            session.commit()
        return lease, str(status)

    def release(self, lease: Lease) -> None:
        with self.db.session() as session:
            leases.release(session, lease)
            session.commit()

    def recover(self, owner: str, *, only_instance: bool) -> int:
        """At startup: free the leases a previous life of this instance held (every lease, when
        this is the only instance the database can have: SQLite). Returns how many."""
        with self.db.session() as session:
            freed = leases.release_owner(session, owner=None if only_instance else owner)
            session.commit()
        return freed

    def sweep(self, owner: str) -> list[tuple[str, float]]:
        """Unfinished trials no live instance runs, with their grace windows (from now: the
        participant gets the whole window after a crash or restart). Those left 'running' with
        a free lease (their instance stopped or restarted) become 'paused'; those whose owner
        stopped renewing stay as they are (it may only have lost the database for a while)."""
        found: list[tuple[str, float]] = []
        now = time.time()
        with self.db.session() as session:
            stale = leases.stale_trials(session, statuses=(trial_store.RUNNING, trial_store.PAUSED), now=now)
            for trial_id, stale_s in stale:
                trial = trial_store.get_trial(session, trial_id=trial_id)
                if trial is None:
                    continue
                if trial.status == trial_store.RUNNING and stale_s == float("inf"):
                    with session.begin_nested():
                        lease = leases.take_stale(session, trial_id=trial_id, owner=owner, now=now, min_stale=stale_s)
                        if lease is None:
                            continue  # just taken by the instance its participant reached (maybe this one)
                        trial_store.update_trial_progress(session, trial_id=trial_id, status=trial_store.PAUSED)
                        leases.release(session, lease)
                runtime = trial_runtime(session, trial_id=trial_id)
                found.append((trial_id, runtime.disconnect_grace_s if runtime else 0.0))
            session.commit()
        return found

    def abandon_stored(self, trial_id: str, owner: str, *, unseen_s: float) -> bool:
        """End an unfinished trial that is not in memory here, if no instance has run it for
        `unseen_s` (nobody came back within the grace window). True when it was ended."""
        now = time.time()
        with self.db.session() as session:
            trial = trial_store.get_trial(session, trial_id=trial_id)
            if trial is None or trial.status not in (trial_store.RUNNING, trial_store.PAUSED):
                return False
            lease = leases.take_stale(session, trial_id=trial_id, owner=owner, now=now, min_stale=unseen_s)
            if lease is None:
                return False  # run again meanwhile (or its instance only lost the database)
            metrics = trial_metrics(self._payloads(session, trial_id))
            metrics["pause_log"] = list((trial.last_state or {}).get("pauses", []))
            trial_store.finish_trial(session, trial_id=trial_id, status=trial_store.ABANDONED, metrics=metrics)
            leases.release(session, lease)
            session.commit()
        log.info("trial %s abandoned: no reconnect within the grace window after restart", trial_id)
        return True

    # -- resume --------------------------------------------------------------------------------
    def rebuild(self, runtime: TrialRuntime, fresh: TrialRunner) -> Resumed:
        """The trial at its last stored tick, with its running time and pauses (the one in
        progress ends when it resumes): from the resume point, checked by replaying the stored
        events; from the events alone when they disagree. Raises ValueError when neither works."""
        with self.db.session() as session:  # read under this instance's lease: final
            rows = self._payloads(session, runtime.trial_id)
            trial = trial_store.get_trial(session, trial_id=runtime.trial_id)
            snap = trial.last_state if trial is not None else None
        if snap:
            runner = fresh
            runner.restore(snap)
            result = replay(runner.kitchen, runtime.seed, rows)
            if result.ok and state_digest(result.final) == snap.get("digest") == state_digest(runner.state):
                current = dict(snap.get("paused") or {"reason": "server_restart", "started_at": snap.get("saved_at")})
                current["tick"] = runner.state.tick
                pauses = PauseLog(current=current, ended=[dict(p) for p in snap.get("pauses", [])])
                return Resumed(runner, float(snap.get("elapsed_s", 0.0)), pauses)
            log.warning("trial %s: stored resume point does not match its events; rebuilding", runtime.trial_id)
        rebuilt = TrialRunner.from_rows(fresh.kitchen, seed=runtime.seed, max_ticks=fresh.max_ticks, rows=rows)
        last = max(rows, key=lambda r: int(r["tick"])) if rows else {}
        pauses = PauseLog(
            current={"reason": "server_restart", "started_at": None, "tick": rebuilt.state.tick},
            ended=[dict(p) for r in rows for p in (r.get("pauses") or []) if isinstance(p, Mapping)],
        )
        return Resumed(rebuilt, float(last.get("elapsed_s") or 0.0), pauses)

    def mark_interrupted(self, lease: Lease) -> None:
        with self.db.session() as session:
            leases.fence(session, lease, now=time.time())
            trial_store.update_trial_progress(session, trial_id=lease.trial_id, status=trial_store.INTERRUPTED)
            leases.release(session, lease)
            session.commit()

    # -- writing (each fenced by the trial's lease) ------------------------------------------
    def write(self, batch: Sequence[Write], *, renew: Sequence[Lease] = ()) -> set[str]:
        """One transaction for every trial's new rows, with their leases renewed (and `renew`'s,
        trials with nothing to write); returns the trials whose lease was lost, whose rows are
        not written (another instance runs them now). Per trial on a conflict (a tick already
        stored, e.g. a retried batch whose first commit did land). The periodic flush (no
        status changes) is a few bulk statements: per-trial ORM work here holds the GIL that
        the tick loop needs (measured 3.5 ms a trial a flush, half the server's CPU at N=50)."""
        try:
            return self._write_batch(batch, renew)
        except Exception as exc:
            if not is_data_error(exc) or not any(item.rows for item in batch):
                raise
            return self._write_isolated(batch, renew)

    def _write_batch(self, batch: Sequence[Write], renew: Sequence[Lease]) -> set[str]:
        try:
            with self.db.session() as session:
                lost = leases.renew(session, [item.lease for item in batch] + list(renew), now=time.time())
                held = [item for item in batch if item.trial_id not in lost]
                plain = [item for item in held if item.status is None]
                trial_store.append_events_bulk(
                    session,
                    rows=[
                        {"trial_id": item.trial_id, "lease_epoch": item.lease.epoch, **row}
                        for item in plain
                        for row in item.rows
                    ],
                )
                trial_store.record_progress_bulk(
                    session,
                    progress=[
                        {"trial_id": item.trial_id, "last_tick": item.last_tick, "last_state": item.snapshot}
                        for item in plain
                    ],
                )
                for item in held:
                    if item.status is not None:
                        self._write_one(session, item, item.rows)
                session.commit()
            return lost
        except IntegrityError:
            lost = set()
            for item in batch:
                with self.db.session() as session:
                    if leases.renew(session, [item.lease], now=time.time()):
                        lost.add(item.trial_id)
                        continue
                    stored = trial_store.get_trial(session, trial_id=item.trial_id)
                    done = stored.last_tick if stored and stored.last_tick is not None else 0
                    self._write_one(session, item, [r for r in item.rows if int(r["tick"]) >= done])
                    session.commit()
            return lost

    def _write_isolated(self, batch: Sequence[Write], renew: Sequence[Lease]) -> set[str]:
        """A batch the database refused for its data: each trial on its own, so one trial's
        refused rows (kept in the quarantine folder) hold back nobody else's. Its resume point
        stays where it was (its stored rows must replay to it); a status change is still
        recorded. A transient error on the way raises as usual (the caller keeps every write
        in memory; those already written here are skipped as stored ticks on the next try)."""
        lost = self._write_batch([], renew) if renew else set()
        for item in batch:
            try:
                lost |= self._write_batch([item], ())
                continue
            except Exception as exc:
                if not is_data_error(exc):
                    raise
                self.quarantine.keep(item.trial_id, item.rows, lease_epoch=item.lease.epoch, error=exc)
            if item.status is not None:
                try:
                    lost |= self._write_batch([replace(item, rows=[])], ())
                    continue
                except Exception as exc:
                    if not is_data_error(exc):
                        raise
                    log.error("trial %s: status %s refused too (%s)", item.trial_id, item.status, exc)
            lost |= self._write_batch([], [item.lease])
        return lost

    @staticmethod
    def _write_one(session: Session, item: Write, rows: list[dict[str, Any]]) -> None:
        trial_store.append_events(session, trial_id=item.trial_id, rows=rows, lease_epoch=item.lease.epoch)
        trial_store.update_trial_progress(
            session, trial_id=item.trial_id, status=item.status, last_tick=item.last_tick, last_state=item.snapshot
        )

    def finish(
        self, item: Write, *, participant_id: str, status: str, orders: int, extra: dict[str, Any]
    ) -> dict[str, Any]:
        """Write the last rows, compute the metrics from every stored row, end the trial and
        free its lease; returns the participant's `trial_end` (with their next step, now that
        this trial is over). LeaseLost when another instance runs it now (nothing written).
        Last rows the database refuses for their data go to the quarantine folder and the trial
        ends with the rows stored before them (`quarantined_rows` in its metrics)."""
        try:
            return self._finish(item, participant_id=participant_id, status=status, orders=orders, extra=extra)
        except Exception as exc:
            if not is_data_error(exc) or not item.rows:
                raise
            self.quarantine.keep(item.trial_id, item.rows, lease_epoch=item.lease.epoch, error=exc)
            extra = {**extra, "quarantined_rows": len(item.rows)}
            return self._finish(
                replace(item, rows=[]), participant_id=participant_id, status=status, orders=orders, extra=extra
            )

    def _finish(
        self, item: Write, *, participant_id: str, status: str, orders: int, extra: dict[str, Any]
    ) -> dict[str, Any]:
        with self.db.session() as session:
            leases.fence(session, item.lease, now=time.time())
            trial_store.append_events(session, trial_id=item.trial_id, rows=item.rows, lease_epoch=item.lease.epoch)
            trial_store.update_trial_progress(
                session, trial_id=item.trial_id, last_tick=item.last_tick, last_state=item.snapshot
            )
            metrics = {**trial_metrics(self._payloads(session, item.trial_id)), **extra}
            trial_store.finish_trial(session, trial_id=item.trial_id, status=status, metrics=metrics)
            leases.release(session, item.lease)
            session.commit()
            participant = session.get(Participant, participant_id)
            assert participant is not None
            progress = flow.progress(session, participant=participant)
        summary = participant_summary(metrics, orders=orders)
        return trial_end_message(item.trial_id, status, item.last_tick, summary, progress)

    @staticmethod
    def _payloads(session: Session, trial_id: str) -> list[dict[str, Any]]:
        return [e.payload for e in trial_store.list_events(session, trial_id=trial_id, limit=MAX_EVENTS)]
