"""What ``cprim import PATH`` imports: PATH itself, or every log found under a folder.

A folder with ``metadata.yaml`` is one rosbag2 bag. Another folder is walked recursively
(in name order, symbolic links to folders not followed): every rosbag2 bag folder in it (not
looked into further), every ``.mcap``, ``.bag`` (ROS 1), ``.csv`` and ``.dat`` file. The
data directory itself is skipped when it lies inside the folder, so that a second import
does not import the files the first one wrote.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from cprim.services.errors import ConfigError

#: Suffixes of the log files a folder import takes (compared case-insensitively).
LOG_SUFFIXES = (".mcap", ".bag", ".csv", ".dat")


@dataclass(frozen=True)
class Inputs:
    """The logs to import and whether ``PATH`` was a folder of them."""

    paths: tuple[Path, ...]
    folder: bool


def is_bag_folder(path: Path) -> bool:
    """Whether ``path`` is a rosbag2 bag (a folder with ``metadata.yaml``)."""
    return path.is_dir() and (path / "metadata.yaml").is_file()


def _walk(folder: Path, skip: Path | None) -> list[Path]:
    found: list[Path] = []
    try:
        entries = sorted(os.scandir(folder), key=lambda entry: entry.name)
    except OSError as exc:
        raise ConfigError(f"{folder}: cannot read the folder ({exc.strerror or exc})") from None
    for entry in entries:
        path = Path(entry.path)
        if entry.is_dir(follow_symlinks=False):
            if skip is not None and path.absolute() == skip:
                continue
            found += [path] if is_bag_folder(path) else _walk(path, skip)
        elif entry.is_file() and path.suffix.lower() in LOG_SUFFIXES:
            found.append(path)
    return found


def find_inputs(path: Path, data_dir: Path) -> Inputs:
    """The logs ``cprim import PATH`` takes (module docstring).

    Raises
    ------
    ConfigError
        ``PATH`` does not exist, cannot be read, or is a folder without any log.
    """
    if not path.exists():
        raise ConfigError(f"{path}: no such file or folder")
    if not path.is_dir() or is_bag_folder(path):
        return Inputs((path,), folder=False)
    found = _walk(path, data_dir.absolute())
    if not found:
        raise ConfigError(
            f"{path}: no logs in this folder or below (looked for rosbag2 bag folders and "
            f"{', '.join(f'*{suffix}' for suffix in LOG_SUFFIXES)} files)"
        )
    return Inputs(tuple(found), folder=True)


def check_data_dir(data_dir: Path) -> Path:
    """``--data-dir`` made absolute and created if missing; refused if it cannot hold logs.

    Raises
    ------
    ConfigError
        It names an existing file, cannot be created, or is not writable.
    """
    target = data_dir.expanduser().absolute()
    if target.exists() and not target.is_dir():
        raise ConfigError(f"--data-dir {data_dir}: is a file, not a directory")
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--data-dir {data_dir}: cannot create ({exc.strerror or exc})") from None
    if not os.access(target, os.W_OK | os.X_OK):
        raise ConfigError(f"--data-dir {data_dir}: not writable")
    return target


__all__ = ["LOG_SUFFIXES", "Inputs", "check_data_dir", "find_inputs", "is_bag_folder"]
