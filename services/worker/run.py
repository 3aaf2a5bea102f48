"""The worker: claim a job, learn, write the version (or why it failed), repeat.

One :class:`Worker` runs jobs one at a time: in ``cprim worker`` (its own process; start
several, on PostgreSQL on several hosts) or as a thread of ``cprim serve``. For each job:

1. claim it under a lease (:mod:`services.worker.claim`); a heartbeat thread renews the
   lease every third of it while the job runs;
2. read the demonstrations (:mod:`services.worker.inputs`: cut, compensated; MCAP decoding
   bounded by ``WorkerOptions.decode``);
3. learn them with the job's parameters (``pipeline.learn_any``: version 2 when every
   demonstration carries orientation and torque, about the request's
   ``reference_point_m``, else version 1); draw the figures. Steps 2-3 run in
   a child process with an address-space limit (:mod:`services.worker.isolate`) unless
   ``WorkerOptions.memory_bytes`` is ``None``;
4. write the version and mark the job done in one transaction
   (:func:`services.registry.jobs.complete_job`), or mark it failed with the
   ``PipelineError`` message, or the limit it hit (``memory_limit``,
   ``learning_process_died``: failed once, never retried).

A worker killed mid-job leaves the job ``running`` with a lease that runs out; the next claim
takes it over, and the completion's claim check plus ``versions.job_id`` being unique make
sure one version results. A database outage is waited out (the job is left to its lease).
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
import socket
import tempfile
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cprim.schemas import LearningParams, LearningWarning
from cprim.schemas.primitive_v2 import AnyRecord
from cprim.schemas.rotation import RotationParams
from cprim.services.registry.catalog import Catalog
from cprim.services.registry.database import Database
from cprim.services.registry.errors import (
    CatalogError,
    DatabaseUnavailableError,
    LeaseLostError,
    LogNotFoundError,
)
from cprim.services.registry.jobs import Claim, NewVersion, VersionRef, complete_job, fail_job
from cprim.services.worker.claim import (
    DEFAULT_MAX_ATTEMPTS,
    abandon_exhausted,
    claim_job,
    renew_lease,
)
from cprim.services.worker.errors import LearningLimitError
from cprim.services.worker.isolate import Learner

if TYPE_CHECKING:
    from cprim.pipeline.logs import DecodeLimits

logger = logging.getLogger("cprim.worker")
#: Called when a job ends: (state ``done`` / ``failed``, seconds from claim to end).
JobListener = Callable[[str, float], None]


@dataclass(frozen=True)
class WorkerOptions:
    """How a worker claims and waits.

    Attributes
    ----------
    lease_s
        A claim is good for this long unless renewed (renewed every ``lease_s / 3``).
    poll_s
        Sleep between looks for work when the queue is empty.
    max_attempts
        A job whose workers died this many times fails for good.
    figures
        Draw the learning figures (the PNG of each version).
    decode
        How much an MCAP log may decompress to (default: the pipeline's).
    memory_bytes
        Learn in a child process with this address-space limit, bytes; ``None``: learn in
        this process.
    """

    lease_s: float = 30.0
    poll_s: float = 0.5
    max_attempts: int = DEFAULT_MAX_ATTEMPTS
    figures: bool = True
    decode: DecodeLimits | None = None
    memory_bytes: int | None = 4096 * 1024 * 1024


def worker_id() -> str:
    """A unique name for a worker: host, process and a random part."""
    return f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:6]}"


def _error_code(exc: BaseException) -> str:
    name = type(exc).__name__.removesuffix("Error")
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower() or "error"


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _figure_png(result: object, labels: list[str] | None = None) -> bytes | None:
    from cprim.pipeline.figures import plot_learning  # noqa: PLC0415 - matplotlib only when drawing

    with tempfile.TemporaryDirectory(prefix="cprim-figure-") as folder:
        path = Path(folder) / "figure.png"
        try:
            plot_learning(result, path, labels=labels)  # type: ignore[arg-type]
        except Exception:
            logger.exception("worker: cannot draw the figures; the version has none")
            return None
        return path.read_bytes()


def learn_version(
    paths: dict[str, str],
    request: dict[str, Any],
    figures: bool = True,
    decode: DecodeLimits | None = None,
    labels: list[str] | None = None,
) -> NewVersion:
    """Everything a job writes, computed from its request (no database access).

    Parameters
    ----------
    paths
        The file of each log the request names (:func:`services.worker.inputs.log_paths`).
    request
        The job's request.
    figures
        Draw the learning figures.
    decode
        How much an MCAP log may decompress to.
    labels
        A name per demonstration for the figures
        (:func:`services.worker.inputs.demonstration_labels`); default: from the sources.

    Raises
    ------
    PipelineError
        If the job cannot succeed as asked.
    """
    # the learning stack loads once, on demand
    from cprim.pipeline.learn_any import learn_any  # noqa: PLC0415
    from cprim.services.worker.inputs import load_inputs  # noqa: PLC0415

    inputs = load_inputs(paths, request, decode)
    params = LearningParams.model_validate(request.get("params") or {})
    rotation = request.get("rotation_params")
    learned = learn_any(
        inputs.demonstrations,
        params,
        reference_point_m=request.get("reference_point_m"),
        rotation_params=RotationParams.model_validate(rotation) if rotation is not None else None,
        translation_only=bool(request.get("translation_only", False)),
    )
    result = learned.translation
    record: AnyRecord = learned.record
    if inputs.warnings and record.evidence is not None:
        read_warnings = [LearningWarning(code="log_read", message=m) for m in inputs.warnings]
        evidence = record.evidence.model_copy(
            update={"warnings": [*read_warnings, *record.evidence.warnings]}
        )
        record = record.model_copy(update={"evidence": evidence})
    body = record.model_dump_json()
    digest = hashlib.sha256(body.encode("utf-8")).hexdigest()
    return NewVersion(
        record_json=body,
        etag=f'"{digest[:32]}"',
        n_compliant_axes=record.n_compliant_axes,
        sources=inputs.sources,
        params=params.model_dump(mode="json"),
        package_version=record.provenance.package_version if record.provenance else "unknown",
        figure_png=_figure_png(result, labels) if figures else None,
    )


class _Heartbeat:
    """Renews a claim's lease every third of it until stopped."""

    def __init__(self, database: Database, claim: Claim, lease_s: float) -> None:
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._run,
            args=(database, claim, lease_s),
            daemon=True,
            name=f"lease-{claim.job_id[:8]}",
        )

    def _run(self, database: Database, claim: Claim, lease_s: float) -> None:
        while not self._stop.wait(lease_s / 3.0):
            try:
                if not renew_lease(database, claim, lease_s):
                    logger.warning("worker: lost the lease of job %s", claim.job_id)
                    return
            except DatabaseUnavailableError as exc:
                logger.warning("worker: cannot renew the lease of %s: %s", claim.job_id, exc)

    def __enter__(self) -> _Heartbeat:
        self._thread.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self._stop.set()
        self._thread.join()


class Worker:
    """Claims and runs jobs until stopped (module docstring).

    Parameters
    ----------
    database, catalog
        Where the jobs and versions are, and where the logs are catalogued.
    options
        Lease, polling and figures.
    on_finished
        Told how each job ended (for metrics).
    """

    def __init__(
        self,
        database: Database,
        catalog: Catalog,
        options: WorkerOptions | None = None,
        on_finished: JobListener | None = None,
    ) -> None:
        self.database = database
        self.catalog = catalog
        self.options = options or WorkerOptions()
        self.id = worker_id()
        self._on_finished = on_finished
        self._wake = threading.Event()
        self._next_sweep_s = 0.0
        memory_bytes = self.options.memory_bytes
        self._learner = Learner(memory_bytes) if memory_bytes is not None else None

    def wake(self) -> None:
        """Look for work now rather than after the poll interval (a job was just queued)."""
        self._wake.set()

    def run_once(self) -> VersionRef | str | None:
        """Run one job if there is one: its version, ``"failed"``, ``"lost"`` or ``None``.

        Raises
        ------
        DatabaseUnavailableError
            If the database cannot be reached to claim.
        """
        if time.monotonic() >= self._next_sweep_s:
            abandon_exhausted(self.database, self.options.max_attempts)
            self._next_sweep_s = time.monotonic() + self.options.lease_s
        claim = claim_job(self.database, self.id, self.options.lease_s, self.options.max_attempts)
        if claim is None:
            return None
        started_s = time.monotonic()
        logger.info(
            "worker %s: job %s (%s), attempt %d", self.id, claim.job_id, claim.name, claim.attempt
        )
        with _Heartbeat(self.database, claim, self.options.lease_s):
            outcome = self._run(claim)
        if self._on_finished is not None and outcome != "lost":
            state = "failed" if outcome == "failed" else "done"
            self._on_finished(state, time.monotonic() - started_s)
        return outcome

    def _run(self, claim: Claim) -> VersionRef | str:
        from cprim.pipeline.errors import PipelineError  # noqa: PLC0415 - loaded with the pipeline

        try:
            try:
                version = self._learn(claim)
            except (PipelineError, LogNotFoundError) as exc:
                fail_job(self.database, claim, _error_code(exc), _one_line(exc))
                logger.info("worker: job %s failed: %s", claim.job_id, _one_line(exc))
                return "failed"
            except LearningLimitError as exc:
                fail_job(self.database, claim, exc.code, _one_line(exc))
                logger.warning("worker: job %s failed: %s", claim.job_id, _one_line(exc))
                return "failed"
            except (CatalogError, DatabaseUnavailableError):
                raise
            except Exception as exc:
                logger.exception("worker: job %s: unexpected error", claim.job_id)
                fail_job(self.database, claim, "internal_error", _one_line(exc))
                return "failed"
            ref = complete_job(self.database, claim, version)
        except LeaseLostError as exc:
            logger.warning("worker: %s", exc)
            return "lost"
        logger.info("worker: job %s -> %s version %d", claim.job_id, ref.name, ref.number)
        return ref

    def _learn(self, claim: Claim) -> NewVersion:
        from cprim.services.worker.inputs import demonstration_labels, log_paths  # noqa: PLC0415

        paths = log_paths(self.catalog, claim.request)
        figures = self.options.figures
        labels = (
            demonstration_labels(self.catalog, self.database, claim.request) if figures else None
        )
        decode = self.options.decode
        if self._learner is None:
            return learn_version(paths, claim.request, figures, decode, labels)
        from cprim.pipeline.logs import DecodeLimits  # noqa: PLC0415

        return self._learner.learn(paths, claim.request, figures, decode or DecodeLimits(), labels)

    def close(self) -> None:
        """Stop the learning child process, if any."""
        if self._learner is not None:
            self._learner.close()

    def run(self, stop: threading.Event) -> None:
        """Run jobs until ``stop`` is set; database outages are logged and waited out."""
        try:
            self._run_until(stop)
        finally:
            self.close()

    def _run_until(self, stop: threading.Event) -> None:
        while not stop.is_set():
            try:
                outcome = self.run_once()
            except (DatabaseUnavailableError, CatalogError) as exc:
                logger.warning("worker: database unavailable (%s); retrying", exc)
                outcome = None
                stop.wait(max(self.options.poll_s, 1.0))
            except Exception:
                logger.exception("worker: unexpected error; continuing")
                outcome = None
                stop.wait(max(self.options.poll_s, 1.0))
            if outcome is None:
                self._wake.wait(self.options.poll_s)
                self._wake.clear()


__all__ = ["JobListener", "Worker", "WorkerOptions", "learn_version", "worker_id"]
