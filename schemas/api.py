"""Bodies of the REST API (``services/api``): requests it validates and what it answers.

A version's body is not here: it is the :class:`~schemas.primitive.PrimitiveRecord` itself,
exactly as ``cprim learn --json`` prints it, with the version's identity in headers.
"""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any

from pydantic import AliasChoices, BaseModel, ConfigDict, Field, model_validator

from cprim.schemas.params import LearningParams
from cprim.schemas.robot import RobotName
from cprim.schemas.tool import ToolModel

#: A primitive's (or an alias's) name.
NAME_PATTERN = r"^[a-z0-9][a-z0-9._-]{0,63}$"
#: Ids of logs, segments, jobs and tokens: letters, digits and ``._:-``.
ID_PATTERN = r"^[A-Za-z0-9._:-]{1,64}$"
#: Free text stored from a request: printable, no control characters.
TEXT_PATTERN = r"^[^\x00-\x1f\x7f]*$"
#: Largest nanosecond time (a signed 64-bit column).
MAX_NS = 2**63 - 1
#: Largest version number (a 32-bit column).
MAX_VERSION = 2**31 - 1

Name = Annotated[str, Field(pattern=NAME_PATTERN, description="^[a-z0-9][a-z0-9._-]{0,63}$")]
Identifier = Annotated[str, Field(pattern=ID_PATTERN)]
TimeNs = Annotated[int, Field(ge=0, le=MAX_NS)]
FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]


class ErrorDetail(BaseModel):
    """What went wrong: a stable ``code``, a message for people, the offending input."""

    code: str
    message: str
    field: str | None = None


class ErrorBody(BaseModel):
    """Every error response."""

    error: ErrorDetail


class DemonstrationRef(BaseModel):
    """One demonstration: a log (all of it, or ``[start_ns, end_ns]``) or a stored segment.

    Times are the log's header stamps, nanoseconds; ``start`` and ``end`` are accepted as
    other names of ``start_ns`` and ``end_ns``.
    """

    model_config = ConfigDict(extra="forbid")

    log_id: Identifier | None = None
    start_ns: TimeNs | None = Field(None, validation_alias=AliasChoices("start_ns", "start"))
    end_ns: TimeNs | None = Field(None, validation_alias=AliasChoices("end_ns", "end"))
    segment_id: Identifier | None = None

    @model_validator(mode="after")
    def _one_source(self) -> DemonstrationRef:
        if (self.log_id is None) == (self.segment_id is None):
            raise ValueError("give either log_id (with optional start_ns, end_ns) or segment_id")
        if self.segment_id is not None and (self.start_ns is not None or self.end_ns is not None):
            raise ValueError("a segment has its own span: give start_ns/end_ns with log_id only")
        if self.start_ns is not None and self.end_ns is not None and self.end_ns <= self.start_ns:
            raise ValueError(f"end_ns ({self.end_ns}) must be after start_ns ({self.start_ns})")
        return self


class PrimitiveRequest(BaseModel):
    """``POST /primitives``: learn (a new version of) primitive ``name``."""

    model_config = ConfigDict(extra="forbid")

    name: Name
    demonstrations: list[DemonstrationRef] = Field(min_length=1, max_length=100)
    params: LearningParams | None = Field(None, description="Learning parameters (defaults).")
    tool: ToolModel | None = Field(
        None, description="Compensate raw logs with this tool model (none: logs are compensated)."
    )


class JobErrorView(BaseModel):
    """Why a job failed."""

    code: str
    message: str


class JobView(BaseModel):
    """A learning job."""

    id: str
    name: str
    state: str = Field(description="queued, running, done or failed")
    attempts: int
    created_at: datetime
    started_at: datetime | None = None
    finished_at: datetime | None = None
    error: JobErrorView | None = None
    version: int | None = Field(None, description="The version it made, once done.")
    demonstrations: list[dict[str, Any]]
    links: dict[str, str]


class JobList(BaseModel):
    """``GET /jobs``."""

    jobs: list[JobView]


class VersionView(BaseModel):
    """A version's metadata (its body is at ``links.self``)."""

    number: int
    created_at: datetime
    job_id: str | None
    etag: str
    n_compliant_axes: int
    aliases: list[str]
    sources: list[dict[str, Any]]
    params: dict[str, Any]
    package_version: str
    runs: int = Field(0, description="executions reported by robots")
    successes: int = Field(0, description="... of which successful")
    last_run_at: datetime | None = Field(None, description="when the newest was reported")
    links: dict[str, str]


class PrimitiveView(BaseModel):
    """``GET /primitives/{name}``."""

    name: str
    created_at: datetime
    latest: int
    aliases: dict[str, int]
    versions: list[VersionView]


class PrimitiveSummaryView(BaseModel):
    """One entry of ``GET /primitives``."""

    name: str
    created_at: datetime
    updated_at: datetime
    latest: int
    n_versions: int
    links: dict[str, str]


class PrimitiveList(BaseModel):
    """``GET /primitives``."""

    primitives: list[PrimitiveSummaryView]


class AliasRequest(BaseModel):
    """``PUT /primitives/{name}/aliases/{alias}``: point the alias at this version."""

    model_config = ConfigDict(extra="forbid")

    version: int = Field(ge=1, le=MAX_VERSION)


class AliasView(BaseModel):
    """An alias and the version it names."""

    name: str
    alias: str
    version: int


class ExecutionReport(BaseModel):
    """``POST .../executions``: what an executor saw when it ran a version."""

    model_config = ConfigDict(extra="forbid")

    success: bool
    final_position_m: tuple[FiniteFloat, FiniteFloat, FiniteFloat]
    final_orientation_xyzw: tuple[FiniteFloat, FiniteFloat, FiniteFloat, FiniteFloat] | None = None
    peak_force_n: FiniteFloat = Field(ge=0.0, le=1e6)
    duration_s: FiniteFloat = Field(ge=0.0, le=1e6)
    stop_reason: str = Field("", max_length=64, pattern=TEXT_PATTERN)
    robot: str = Field(
        "",
        max_length=255,
        pattern=TEXT_PATTERN,
        description="Where it ran (a robot, or the sim's 'cell/<scene>'); a bound token's robot.",
    )


class ExecutionView(ExecutionReport):
    """A stored execution report."""

    id: str
    name: str
    version: int
    reported_at: datetime


class ExecutionList(BaseModel):
    """``GET .../executions``."""

    executions: list[ExecutionView]


class LogView(BaseModel):
    """A catalogued log (times: the MCAP log times, ns; counts per topic)."""

    id: str
    robot: str
    status: str
    created_at: datetime
    start_ns: int | None = None
    end_ns: int | None = None
    topics: dict[str, str]
    message_counts: dict[str, int]
    sha256: str | None = None
    size_bytes: int | None = None
    links: dict[str, str]


class LogList(BaseModel):
    """``GET /logs``."""

    logs: list[LogView]


class SegmentView(BaseModel):
    """A demonstration found in a log; use its ``id`` as a ``segment_id``."""

    id: str
    log_id: str
    ordinal: int
    start_ns: int
    end_ns: int
    duration_s: float
    label: str
    reason: str


class SegmentList(BaseModel):
    """``GET /logs/{id}/segments``."""

    log_id: str
    segments: list[SegmentView]


class TokenRequest(BaseModel):
    """``POST /tokens``."""

    model_config = ConfigDict(extra="forbid")

    scopes: list[str] = Field(min_length=1, max_length=5)
    label: str = Field("", max_length=255, pattern=TEXT_PATTERN)
    robot: RobotName | None = Field(
        None, description="Bind the token to this robot: it reports executions for it only."
    )


class TokenView(BaseModel):
    """A token's record; ``token`` is only ever present in the answer that made it."""

    id: str
    scopes: list[str]
    label: str
    created_at: datetime
    revoked_at: datetime | None = None
    robot: str | None = None
    token: str | None = None


class TokenList(BaseModel):
    """``GET /tokens``."""

    tokens: list[TokenView]
