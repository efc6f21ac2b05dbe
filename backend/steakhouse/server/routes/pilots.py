"""Simulated pilots of a study, from the dashboard (model participants, never the real data).

    POST /api/admin/studies/{slug}/pilots   {"n": 12, "seed": 0}  → 202 the pilot (status running)
    GET  /api/admin/studies/{slug}/pilots   → this server's pilots of the study, newest first
    GET  /api/admin/pilots/{pilot_id}                              → status, progress, results
    GET  /api/admin/pilots/{pilot_id}/report.html                  → the report (plots inlined)

The pilot runs `steakhouse pilot` in a child process on a server of its own (services/pilots.py);
its results have the shape of the study analysis (`results`: DV → ANOVA), so the dashboard shows
the two side by side. 409 while another pilot runs; 422, before anything starts, when the study
cannot be piloted (not in the studies folder the pilot's server reads, or nothing varies).
"""

from __future__ import annotations

import asyncio
from typing import Annotated, Any

from fastapi import APIRouter, Depends, HTTPException, Request, Response, status
from pydantic import BaseModel, ConfigDict, Field, model_validator

from steakhouse.server.deps import SessionDep, require_admin
from steakhouse.server.routes.exports import NO_STORE
from steakhouse.server.schemas.errors import error_responses
from steakhouse.server.schemas.types import JsonInt
from steakhouse.server.services.pilots import MAX_N, Pilot, PilotBusy, PilotRunner, pilot_problem
from steakhouse.store import studies as study_store

router = APIRouter(
    prefix="/api/admin", tags=["pilots"], dependencies=[Depends(require_admin)], responses=error_responses(401)
)


class PilotCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    n: JsonInt = Field(ge=2, le=MAX_N, description="model participants")
    seed: JsonInt = Field(default=0, ge=0, le=2**31 - 1)
    human: str = Field(default="greedy", max_length=32, description="simulated human: greedy, epsilon, mismatch")
    population: list[Annotated[str, Field(max_length=64)]] = Field(
        default_factory=list, max_length=8, description="traits drawn per participant, TRAIT=MEAN:SD"
    )

    @model_validator(mode="after")
    def _playable(self) -> PilotCreate:
        from steakhouse.agents.humans import parse_population
        from steakhouse.bots.frame_human import check_pilot_model

        check_pilot_model(self.human)  # a ValueError is a 422 naming the models a pilot plays
        parse_population(self.human, self.population)
        return self


class PilotPublic(BaseModel):
    pilot_id: str
    study: str
    n: int
    seed: int
    status: str
    participants_done: int
    error: str | None
    quality: dict[str, Any] | None = Field(
        None, description="deadline misses, completion rate, and whether the result is an estimate"
    )
    human: dict[str, Any] | None = Field(None, description="the model participants that played")
    results: dict[str, Any] | None


def get_runner(request: Request) -> PilotRunner:
    return request.app.state.pilots


RunnerDep = Annotated[PilotRunner, Depends(get_runner)]


def _pilot(runner: PilotRunner, pilot_id: str) -> Pilot:
    pilot = runner.pilots.get(pilot_id)
    if pilot is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no pilot {pilot_id!r}")
    return pilot


@router.post(
    "/studies/{slug}/pilots",
    response_model=PilotPublic,
    status_code=status.HTTP_202_ACCEPTED,
    responses=error_responses(400, 404, 409, 413, 422),
)
async def start_pilot(slug: str, body: PilotCreate, session: SessionDep, runner: RunnerDep) -> PilotPublic:
    # async: the runner starts the pilot as a task on the event loop (a worker thread has no
    # loop: as a plain def this route answered 500); the database lookup goes to a thread.
    if await asyncio.to_thread(study_store.get_study, session, slug=slug) is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, detail=f"no study {slug!r}")
    problem = await asyncio.to_thread(pilot_problem, slug, runner.settings)
    if problem is not None:  # checked before starting: the child would fail after a minute with it
        # 409: the request is well formed; the study, as it stands, cannot be piloted.
        raise HTTPException(status.HTTP_409_CONFLICT, detail=problem)
    try:
        pilot = runner.start(slug, n=body.n, seed=body.seed, human=body.human, population=tuple(body.population))
    except PilotBusy as exc:
        raise HTTPException(status.HTTP_409_CONFLICT, detail=str(exc)) from None
    return PilotPublic(**pilot.public())


@router.get("/studies/{slug}/pilots", response_model=list[PilotPublic], responses=error_responses(422))
def list_pilots(slug: str, runner: RunnerDep) -> list[PilotPublic]:
    """This server's pilots of the study, newest first: a reloaded dashboard shows the running one."""
    return [PilotPublic(**pilot.public()) for pilot in runner.of_study(slug)]


@router.get("/pilots/{pilot_id}", response_model=PilotPublic, responses=error_responses(404, 422))
def read_pilot(pilot_id: str, runner: RunnerDep) -> PilotPublic:
    return PilotPublic(**_pilot(runner, pilot_id).public())


@router.get("/pilots/{pilot_id}/report.html", response_class=Response, responses=error_responses(404, 409, 422))
def read_pilot_report(pilot_id: str, runner: RunnerDep) -> Response:
    pilot = _pilot(runner, pilot_id)
    if pilot.status != "done":
        raise HTTPException(status.HTTP_409_CONFLICT, detail=f"pilot {pilot_id} is {pilot.status}")
    return Response(pilot.report_html(), media_type="text/html; charset=utf-8", headers=NO_STORE)
