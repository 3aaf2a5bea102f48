"""Numpy-array field types for pydantic models, and unit-vector checks.

Arrays are validated once at the boundary (shape, dtype, finiteness) and stored as
read-only ``float64`` / ``int64`` arrays; they serialise to nested lists.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
import numpy.typing as npt
from pydantic import BeforeValidator, PlainSerializer, WithJsonSchema

#: Relative tolerance on the norm of a vector that claims to be a unit vector.
UNIT_TOLERANCE = 1e-3
#: Tolerance on the dot product of vectors that claim to be orthogonal.
ORTHOGONAL_TOLERANCE = 1e-3

#: The one float array type of the project (every package imports it from here).
FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
#: A 3-vector as plain floats (the hot loops avoid numpy scalars).
Vec3 = tuple[float, float, float]


def _first_bad_index(finite: npt.NDArray[np.bool_]) -> int:
    rows = finite.reshape(finite.shape[0], -1).all(axis=1) if finite.ndim > 1 else finite
    return int(np.flatnonzero(~rows)[0])


def check_float_array(value: Any, columns: int | None) -> FloatArray:
    """Return ``value`` as a read-only float64 array of shape (N,) or (N, columns).

    Raises
    ------
    ValueError
        If the shape is wrong or a sample is not finite; the message names the sample index.
    """
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"not an array of numbers ({exc})") from None
    if columns is None:
        if array.ndim != 1:
            raise ValueError(f"expected shape (N,), got {array.shape}")
    elif array.ndim != 2 or array.shape[1] != columns:
        raise ValueError(f"expected shape (N, {columns}), got {array.shape}")
    finite = np.isfinite(array)
    if not finite.all():
        index = _first_bad_index(finite)
        raise ValueError(f"sample {index} is not finite ({array[index].tolist()})")
    array.setflags(write=False)
    return array


def check_int_array(value: Any) -> IntArray:
    """Return ``value`` as a read-only int64 array of shape (N,)."""
    try:
        array = np.array(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"not an array of integers ({exc})") from None
    if array.ndim != 1:
        raise ValueError(f"expected shape (N,), got {array.shape}")
    if array.size and not np.issubdtype(array.dtype, np.integer):
        as_float = array.astype(np.float64)
        if not np.isfinite(as_float).all():
            raise ValueError(f"sample {_first_bad_index(np.isfinite(as_float))} is not finite")
        if not np.array_equal(as_float, np.round(as_float)):
            raise ValueError("timestamps must be integer nanoseconds")
    out = array.astype(np.int64)
    out.setflags(write=False)
    return out


def check_unit_vector(value: Any, what: str = "vector") -> FloatArray:
    """Return a 3-vector normalised to length 1; reject it if it is not unit within tolerance."""
    vector = np.array(value, dtype=np.float64)
    if vector.shape != (3,) or not np.isfinite(vector).all():
        raise ValueError(f"{what} must be 3 finite numbers, got {np.asarray(value).tolist()}")
    norm = float(np.linalg.norm(vector))
    if abs(norm - 1.0) > UNIT_TOLERANCE:
        raise ValueError(f"{what} must be a unit vector, its norm is {norm:.6g}")
    return vector / norm


def _to_list(array: FloatArray | IntArray) -> Any:
    return array.tolist()


def _schema(shape: str) -> WithJsonSchema:
    if shape == "t":
        return WithJsonSchema({"type": "array", "items": {"type": "integer"}})
    if shape == "n":
        return WithJsonSchema({"type": "array", "items": {"type": "number"}})
    width = int(shape)
    row = {"type": "array", "items": {"type": "number"}, "minItems": width, "maxItems": width}
    return WithJsonSchema({"type": "array", "items": row})


TimeArray = Annotated[
    IntArray, BeforeValidator(check_int_array), PlainSerializer(_to_list), _schema("t")
]
Vec3Array = Annotated[
    FloatArray,
    BeforeValidator(lambda v: check_float_array(v, 3)),
    PlainSerializer(_to_list),
    _schema("3"),
]
QuatArray = Annotated[
    FloatArray,
    BeforeValidator(lambda v: check_float_array(v, 4)),
    PlainSerializer(_to_list),
    _schema("4"),
]
