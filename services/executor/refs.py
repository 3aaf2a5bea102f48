"""References to primitive versions as the executor takes them: ``NAME[@ALIAS]``, ``NAME/N``.

``NAME`` alone means ``NAME@latest``. Names and aliases follow the API's pattern
(:data:`schemas.api.NAME_PATTERN`: lower-case letters, digits and ``._-``, starting with a
letter or digit, at most 64 characters); a version number is 1 to 2**31 - 1.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from urllib.parse import quote

from cprim.schemas.api import MAX_VERSION, NAME_PATTERN
from cprim.services.errors import InvalidArgumentError

_NAME = NAME_PATTERN.removeprefix("^").removesuffix("$")
_REF = re.compile(rf"(?P<name>{_NAME})(?:@(?P<alias>{_NAME})|/(?P<version>[0-9]{{1,10}}))?\Z")
#: The alias of a reference that names only the primitive.
DEFAULT_ALIAS = "latest"


@dataclass(frozen=True)
class PrimitiveRef:
    """A primitive version named by alias or by number (exactly one of the two is set).

    Attributes
    ----------
    name
        The primitive's name.
    alias
        The alias (``latest``, ``production``, ...), or ``None`` for a numbered version.
    version
        The version number, or ``None`` for an alias.
    """

    name: str
    alias: str | None = None
    version: int | None = None

    @property
    def immutable(self) -> bool:
        """Whether the reference always names the same body (a numbered version)."""
        return self.version is not None

    @property
    def url_path(self) -> str:
        """The API path of the version's body."""
        if self.version is not None:
            return f"/primitives/{quote(self.name)}/versions/{self.version}"
        return f"/primitives/{quote(self.name)}@{quote(str(self.alias))}"

    def numbered(self, version: int) -> PrimitiveRef:
        """The reference to version ``version`` of the same primitive."""
        return PrimitiveRef(self.name, version=version)

    def __str__(self) -> str:
        if self.version is not None:
            return f"{self.name}/{self.version}"
        return f"{self.name}@{self.alias}"


def parse_ref(text: str) -> PrimitiveRef:
    """Parse ``NAME``, ``NAME@ALIAS`` or ``NAME/VERSION``.

    Raises
    ------
    InvalidArgumentError
        One line naming the reference and the expected forms.
    """
    found = _REF.match(text.strip())
    version = int(found["version"]) if found and found["version"] else None
    if found is None or (version is not None and not 1 <= version <= MAX_VERSION):
        raise InvalidArgumentError(
            f"invalid primitive reference {text!r}: expected NAME, NAME@ALIAS or NAME/VERSION "
            f"(names and aliases match {NAME_PATTERN}, versions are 1 to {MAX_VERSION})"
        )
    if version is not None:
        return PrimitiveRef(found["name"], version=version)
    return PrimitiveRef(found["name"], alias=found["alias"] or DEFAULT_ALIAS)


__all__ = ["DEFAULT_ALIAS", "PrimitiveRef", "parse_ref"]
