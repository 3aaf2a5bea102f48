"""Learning in a child process with a memory cap, so a runaway job cannot take its host down.

A :class:`Learner` keeps one child process (``spawn``: no threads or locks inherited from
the API) whose address space is capped with ``resource.setrlimit(RLIMIT_AS, ...)`` before it
imports the learning stack. The child reads the logs, learns and draws; the parent only
sends the job's request and the logs' paths and gets back the version to write. What can go
wrong stays in the child:

- the job needs more memory than the cap: the child's ``MemoryError`` comes back as
  :class:`~services.worker.errors.LearningLimitError` (``memory_limit``), and the job fails once,
  deterministically, naming the limit (no retry: a retry would hit the same limit). The
  child keeps a few MiB of address space in reserve and frees it on ``MemoryError``, so
  that it can still send the error back instead of dying of it;
- the child dies (the kernel's OOM killer, a crash in native code): the job fails once
  with ``learning_process_died``, and the next job gets a fresh child.

The child stays up between jobs, so the learning stack is imported once.
"""

from __future__ import annotations

import ctypes
import mmap
import multiprocessing
import os
import resource
import signal
import sys
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import TYPE_CHECKING, Any

from cprim.services.worker.errors import LearningLimitError

if TYPE_CHECKING:
    from cprim.pipeline.logs import DecodeLimits
    from cprim.services.registry.jobs import NewVersion

_PR_SET_PDEATHSIG = 1
#: Threads of the numeric libraries in the child (each reserves address space).
_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


#: What the dynamic loader says when the address-space cap stops it mapping a library.
_NO_MAPPING = "failed to map segment from shared object"
#: Address space the child holds (mapped, never touched) and frees when it runs out: room
#: to pickle the MemoryError and send it back. Without it, how far the imports get before
#: the cap stops them decides whether the child reports or dies.
_RESERVE_BYTES = 16 * 1024 * 1024
_reserve: list[mmap.mmap] = []


def _start_child(memory_bytes: int) -> None:
    for variable in _THREAD_VARIABLES:
        os.environ.setdefault(variable, "1")
    resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
    _reserve.append(mmap.mmap(-1, _RESERVE_BYTES))
    if sys.platform == "linux":  # die with the parent (a worker killed with SIGKILL)
        ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


def _learn_in_child(
    paths: dict[str, str],
    request: dict[str, Any],
    figures: bool,
    decode_bytes: tuple[int, int],
    labels: list[str] | None = None,
) -> NewVersion:
    # Arguments are plain values: unpickling them imports nothing, so that a MemoryError of
    # the (capped) imports below is raised here, and comes back to the parent as such.
    try:
        from cprim.pipeline.logs import DecodeLimits  # noqa: PLC0415 - imported in the child
        from cprim.services.worker.run import learn_version  # noqa: PLC0415

        decode = DecodeLimits(max_chunk_bytes=decode_bytes[0], max_total_bytes=decode_bytes[1])
        return learn_version(paths, request, figures, decode, labels)
    except (MemoryError, ImportError) as exc:
        if isinstance(exc, MemoryError) or _NO_MAPPING in str(exc):  # the cap (see learn)
            while _reserve:  # room to send the error back (the parent then ends this child)
                _reserve.pop().close()
        raise


class Learner:
    """The learning child process (module docstring).

    Parameters
    ----------
    memory_bytes
        The child's address-space limit, bytes (``CPRIM_LEARN_MEMORY_BYTES``).
    """

    def __init__(self, memory_bytes: int) -> None:
        self.memory_bytes = memory_bytes
        self._pool: ProcessPoolExecutor | None = None

    def _executor(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                max_workers=1,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_start_child,
                initargs=(self.memory_bytes,),
            )
        return self._pool

    def learn(
        self,
        paths: dict[str, str],
        request: dict[str, Any],
        figures: bool,
        decode: DecodeLimits,
        labels: list[str] | None = None,
    ) -> NewVersion:
        """Learn a job in the child; its version (``labels``: the figures' names).

        Raises
        ------
        pipeline.errors.PipelineError
            The job cannot succeed as asked (as raised in the child).
        LearningLimitError
            The child ran out of its memory, or died.
        """
        decode_bytes = (decode.max_chunk_bytes, decode.max_total_bytes)
        future = self._executor().submit(
            _learn_in_child, paths, request, figures, decode_bytes, labels
        )
        try:
            return future.result()
        except (MemoryError, ImportError) as exc:
            # The loader's mmap of a library fails under the cap as an ImportError.
            if isinstance(exc, ImportError) and _NO_MAPPING not in str(exc):
                raise
            self.close()  # a fresh child: the old one may be fragmented
            raise LearningLimitError(
                f"learning needed more memory than the limit of {self.memory_bytes} bytes "
                "(CPRIM_LEARN_MEMORY_BYTES)",
                code="memory_limit",
            ) from None
        except BrokenProcessPool:
            self.close()
            raise LearningLimitError(
                "the learning process died (killed, or out of memory below the limit of "
                f"{self.memory_bytes} bytes)",
                code="learning_process_died",
            ) from None

    def close(self) -> None:
        """Stop the child (it finishes nothing: call between jobs)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


__all__ = ["Learner"]
