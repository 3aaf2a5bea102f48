"""The pipeline's error hierarchy: every failure on bad input is a ``PipelineError``.

Messages say what is wrong and where (file, channel, sample index), in one line. The
services' errors are rooted in ``ServiceError`` (``services/errors.py``); no name is used in
both trees (``tests/test_errors.py``)::

    PipelineError
    |-- InvalidParameterError             a learning parameter out of range or unknown
    |-- InvalidDemonstrationError         empty, one sample, not finite, time not increasing
    |   '-- NoOverlapError                  the pose and wrench streams do not overlap
    |-- NoMotionError                     never moves enough for a constraint
    |-- NoUsableWindowsError              every window was rejected
    |-- EmptyIntersectionError            the constraints agree on no direction
    |-- LogReadError                      a demonstration file cannot be read
    |   |-- MissingChannelError             no wrench or pose channel, or ambiguous
    |   |-- CorruptLogError                 not a readable log
    |   |-- LogTooLargeError                decompresses past a limit
    |   |-- CsvFormatError                  a CSV without columns or numbers
    |   '-- DatFormatError                  a .dat without columns or numbers
    |-- ToolConfigError                   a tool file or configuration
    |-- SegmentationError                 teach events cannot be interpreted
    |-- ImplausibleForceError             the force breaks passivity
    |   '-- DirectionAgainstMotionError     the direction points against the motion
    '-- AmbiguousPhasesError              opposite motions, none clearly the primitive
"""

from __future__ import annotations


class PipelineError(Exception):
    """Base of every error the pipeline raises on bad input."""


class InvalidParameterError(PipelineError):
    """A learning parameter is out of range or unknown."""


class InvalidDemonstrationError(PipelineError):
    """A demonstration is malformed: empty, one sample, not finite, time not increasing."""


class NoOverlapError(InvalidDemonstrationError):
    """The pose and wrench streams of a demonstration do not overlap in time."""


class NoMotionError(PipelineError):
    """A demonstration never moves enough to give a single constraint."""


class NoUsableWindowsError(PipelineError):
    """Every window of every demonstration was rejected."""


class EmptyIntersectionError(PipelineError):
    """The constraints do not agree on any desired direction."""


class LogReadError(PipelineError):
    """A demonstration file cannot be read."""


class MissingChannelError(LogReadError):
    """An MCAP file lacks the wrench or pose channel, or the choice is ambiguous."""


class CorruptLogError(LogReadError):
    """A file is not a readable log (bad magic, bad record, undecodable message)."""


class LogTooLargeError(LogReadError):
    """A log decompresses to more than a configured limit (a chunk, or the whole file).

    ``limit`` names the limit (``max_chunk_bytes``, ``max_total_bytes``) and ``limit_bytes``
    is its value, so that a service can name its own setting.
    """

    def __init__(self, message: str, *, limit: str, limit_bytes: int) -> None:
        super().__init__(message)
        self.limit = limit
        self.limit_bytes = limit_bytes


class CsvFormatError(LogReadError):
    """A CSV file lacks columns or holds a value that is not a number."""


class DatFormatError(LogReadError):
    """A ``.dat`` (invariants_mat) file lacks columns or holds a value that is not a number."""


class ToolConfigError(PipelineError):
    """A tool file is unreadable or invalid, or a tool configuration is unknown."""


class SegmentationError(PipelineError):
    """Teach events or segmentation input cannot be interpreted."""


class ImplausibleForceError(PipelineError):
    """The force breaks passivity: it looks negated or in the wrong frame."""


class DirectionAgainstMotionError(ImplausibleForceError):
    """The learned direction points more than 90 degrees from most demonstrations' motion."""


class AmbiguousPhasesError(PipelineError):
    """A recording holds motions in opposite directions and none is clearly the primitive."""
