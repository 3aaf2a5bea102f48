"""Bodies of the REST API (``services/api``): requests it validates and what it answers.

A version's body is not here: it is the record (``PrimitiveRecord``, ``PrimitiveRecordV2``)
exactly as ``cprim learn --json`` prints it, its identity in headers; ``GET
/primitives/{ref}`` answers :data:`PrimitiveOrRecord`. Each model's JSON schema carries
examples of real bodies (:mod:`schemas.api_examples`).
"""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import (
    AliasChoices,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationInfo,
    field_validator,
    model_validator,
)

from cprim.schemas import api_examples as examples
from cprim.schemas.params import LearningParams
from cprim.schemas.primitive import PrimitiveRecord
from cprim.schemas.primitive_v2 import PrimitiveRecordV2, record_tag
from cprim.schemas.robot import RobotName
from cprim.schemas.rotation import ReferencePoint, RotationParams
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


def _examples(*bodies: dict[str, Any], extra: Literal["forbid"] | None = None) -> ConfigDict:
    """A model's config whose JSON schema shows ``bodies`` as its ``examples``."""
    return ConfigDict(json_schema_extra={"examples": list(bodies)}, extra=extra)


class ErrorDetail(BaseModel):
    """What went wrong: a stable ``code``, a message for people, the offending input."""

    model_config = _examples(examples.ERROR_NOT_FOUND["error"])

    code: str = Field(description="Stable, for programs: not_found, invalid_request, ...")
    message: str = Field(description="For people: what and where")
    field: str | None = Field(None, description="The input to blame, e.g. demonstrations[0].log_id")


class ErrorBody(BaseModel):
    """Every error response."""

    model_config = _examples(examples.ERROR_NOT_FOUND, examples.ERROR_INVALID)

    error: ErrorDetail


class DemonstrationRef(BaseModel):
    """One demonstration: a log (all of it, or ``[start_ns, end_ns]``) or a stored segment.

    Times are the log's header stamps, nanoseconds; ``start`` and ``end`` are accepted as
    other names of ``start_ns`` and ``end_ns``.
    """

    model_config = _examples(
        {"log_id": examples.LOG_ID},
        {"segment_id": examples.SEGMENT_ID},
        {"log_id": examples.LOG_ID, "start_ns": examples.START_NS, "end_ns": examples.END_NS},
        extra="forbid",
    )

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

    model_config = _examples(
        examples.LEARN_FROM_LOGS,
        examples.LEARN_FROM_SEGMENT,
        examples.LEARN_FROM_SPAN,
        examples.LEARN_6D,
        extra="forbid",
    )

    name: Name
    demonstrations: list[DemonstrationRef] = Field(min_length=1, max_length=100)
    params: LearningParams | None = Field(None, description="Learning parameters (defaults).")
    tool: ToolModel | None = Field(
        None, description="Compensate raw logs with this tool model (none: logs are compensated)."
    )
    reference_point_m: ReferencePoint | None = Field(
        None, description="Version 2: centre of compliance, tool frame, m (none: tool origin)"
    )
    rotation_params: RotationParams | None = Field(None, description="Version 2 (defaults)")
    translation_only: bool = Field(False, description="Version 1 even from data with rotation")

    @field_validator("translation_only")
    @classmethod
    def _version_1_alone(cls, value: bool, info: ValidationInfo) -> bool:
        given = [k for k in ("reference_point_m", "rotation_params") if info.data.get(k)]
        if value and given:
            raise ValueError(f"asks for version 1, but {given[0]} is for version 2")
        return value


class JobErrorView(BaseModel):
    """Why a job failed."""

    code: str
    message: str


class JobView(BaseModel):
    """A learning job."""

    model_config = _examples(examples.JOB_QUEUED, examples.JOB_DONE)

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

    model_config = _examples({"jobs": [examples.JOB_DONE]})

    jobs: list[JobView]


class VersionView(BaseModel):
    """A version's metadata (its body is at ``links.self``)."""

    model_config = _examples(examples.VERSION)

    number: int
    created_at: datetime
    job_id: str | None
    etag: str
    n_compliant_axes: int = Field(description="translational (both record versions)")
    schema_version: str | None = Field(None, description="its record's: 1, 2 (older: none)")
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

    model_config = _examples(examples.PRIMITIVE)

    name: str
    created_at: datetime
    latest: int
    aliases: dict[str, int]
    versions: list[VersionView]


class PrimitiveSummaryView(BaseModel):
    """One entry of ``GET /primitives``."""

    model_config = _examples(examples.PRIMITIVE_SUMMARY)

    name: str
    created_at: datetime
    updated_at: datetime
    latest: int
    n_versions: int
    links: dict[str, str]


class PrimitiveList(BaseModel):
    """``GET /primitives``."""

    model_config = _examples({"primitives": [examples.PRIMITIVE_SUMMARY]})

    primitives: list[PrimitiveSummaryView]


class AliasRequest(BaseModel):
    """``PUT /primitives/{name}/aliases/{alias}``: point the alias at this version."""

    model_config = _examples({"version": 1}, extra="forbid")

    version: int = Field(ge=1, le=MAX_VERSION)


class AliasView(BaseModel):
    """An alias and the version it names."""

    model_config = _examples(examples.ALIAS)

    name: str
    alias: str
    version: int


class ExecutionReport(BaseModel):
    """``POST .../executions``: what an executor saw when it ran a version."""

    model_config = _examples(examples.EXECUTION_REPORT, extra="forbid")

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

    model_config = _examples(examples.EXECUTION, extra="forbid")

    id: str
    name: str
    version: int
    reported_at: datetime


class ExecutionList(BaseModel):
    """``GET .../executions``."""

    model_config = _examples({"executions": [examples.EXECUTION]})

    executions: list[ExecutionView]


class LogView(BaseModel):
    """A catalogued log (times: the MCAP log times, ns; counts per topic)."""

    model_config = _examples(examples.LOG)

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

    model_config = _examples({"logs": [examples.LOG, examples.OTHER_LOG]})

    logs: list[LogView]


class SegmentView(BaseModel):
    """A demonstration found in a log; use its ``id`` as a ``segment_id``."""

    model_config = _examples(examples.SEGMENT)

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

    model_config = _examples({"log_id": examples.LOG_ID, "segments": [examples.SEGMENT]})

    log_id: str
    segments: list[SegmentView]


class TokenRequest(BaseModel):
    """``POST /tokens``."""

    model_config = _examples(examples.TOKEN_REQUEST, extra="forbid")

    scopes: list[str] = Field(min_length=1, max_length=5)
    label: str = Field("", max_length=255, pattern=TEXT_PATTERN)
    robot: RobotName | None = Field(
        None, description="Bind the token to this robot: it reports executions for it only."
    )


class TokenView(BaseModel):
    """A token's record; ``token`` is only ever present in the answer that made it."""

    model_config = _examples(examples.TOKEN_MADE, examples.TOKEN_ADMIN)

    id: str
    scopes: list[str]
    label: str
    created_at: datetime
    revoked_at: datetime | None = None
    robot: str | None = None
    token: str | None = None


class TokenList(BaseModel):
    """``GET /tokens``."""

    model_config = _examples(
        {"tokens": [examples.TOKEN_ADMIN, {**examples.TOKEN_MADE, "token": None}]}
    )

    tokens: list[TokenView]


def _primitive_or_record(body: Any) -> str:
    """Which of :data:`PrimitiveOrRecord` a body is: a record has a ``frame_id``."""
    record = isinstance(body, PrimitiveRecord | PrimitiveRecordV2)
    if record or (isinstance(body, dict) and "frame_id" in body):
        return "record" if record_tag(body) == "1" else "record_v2"
    return "primitive"


#: ``GET /primitives/{ref}``: ``name`` answers the primitive (:class:`PrimitiveView`),
#: ``name@alias`` the version's body (:class:`~schemas.primitive.PrimitiveRecord`, or
#: :class:`~schemas.primitive_v2.PrimitiveRecordV2` by its ``schema_version``); a record
#: is told by its ``frame_id`` (OpenAPI: ``oneOf``, the three forbid each other's fields).
PrimitiveOrRecord = Annotated[
    Annotated[PrimitiveView, Tag("primitive")]
    | Annotated[PrimitiveRecord, Tag("record")]
    | Annotated[PrimitiveRecordV2, Tag("record_v2")],
    Discriminator(_primitive_or_record),
]


class HealthView(BaseModel):
    """``GET /healthz``: the process answers."""

    model_config = _examples(examples.HEALTH)

    status: Literal["ok"]


class ReadyView(BaseModel):
    """``GET /readyz``: the database answers and is migrated, every start-up step is done."""

    model_config = _examples(examples.READY)

    status: Literal["ready"]
    database: str = Field(description="The database's dialect: sqlite or postgresql")
    steps: dict[str, str] = Field(description="Each start-up step and its state")
