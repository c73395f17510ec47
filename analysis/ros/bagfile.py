"""Writing a ROS 2 bag (a rosbag2 folder: ``metadata.yaml`` and one storage file) whole
or not at all, and opening one for reading with a one-line error."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, TypeVar

from encircle_core.errors import ConfigError

__all__ = ["FORMATS", "require_rosbags", "target_problems", "load_reporting", "write_bag",
           "open_bag", "storage_file"]

FORMATS = ("mcap", "sqlite3")

T = TypeVar("T")


def require_rosbags() -> None:
    """Raise a one-line :class:`ConfigError` when ``rosbags`` (the ``ros`` extra) is
    missing, rather than a traceback."""
    try:
        import rosbags  # noqa: F401
    except ModuleNotFoundError:
        raise ConfigError("ROS 2 bags need the rosbags package (pip install "
                          "'encircle[ros]')") from None


def target_problems(out: str | os.PathLike, fmt: str) -> list[str]:
    """What is wrong with writing a bag of format ``fmt`` at ``out`` (empty: nothing)."""
    out = Path(out)
    problems = []
    if fmt not in FORMATS:
        problems.append(f"unknown bag format {fmt!r} (choose from {', '.join(FORMATS)})")
    if out.exists() and not (out.is_dir() and (out / "metadata.yaml").is_file()):
        problems.append(f"{str(out)!r} exists and is not a ROS 2 bag (not replaced)")
    return problems


def load_reporting(load: Callable[[], T], problems: list[str]) -> T:
    """``load()``, or one :class:`ConfigError` naming every problem at once: its own
    first, then ``problems`` (found beforehand, e.g. with the output path)."""
    try:
        value = load()
    except ConfigError as exc:
        raise ConfigError("\n".join([str(exc), *problems])) from None
    if problems:
        raise ConfigError("\n".join(problems))
    return value


def storage_file(bag: str | os.PathLike) -> Path:
    """The bag's storage file (``BAG/<name>.mcap`` or ``.db3``), what Foxglove opens."""
    bag = Path(bag)
    for suffix in (".mcap", ".db3"):
        if (bag / f"{bag.name}{suffix}").is_file():
            return bag / f"{bag.name}{suffix}"
    raise ConfigError(f"{str(bag)!r} holds no storage file")


def write_bag(out: str | os.PathLike, fmt: str,
              messages: Iterable[tuple[str, str, int, Any]]) -> Path:
    """Write ``messages`` (``(topic, message type, stamp in ns, message)``, in time order)
    into the rosbag2 folder ``out`` (storage ``fmt``, one of :data:`FORMATS`).

    The bag is written in a temporary folder beside ``out`` and renamed into place, so a
    failure leaves no partial bag and an earlier bag at ``out`` intact until the rename.

    Raises
    ------
    ConfigError
        For an unknown format, or ``out`` an existing file or a folder that is not a bag.
    """
    require_rosbags()
    from rosbags.rosbag2 import StoragePlugin, Writer

    from analysis.ros.messages import typestore

    problems = target_problems(out, fmt)
    if problems:
        raise ConfigError("\n".join(problems))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp"))
    try:
        staged = tmp / out.name
        plugin = StoragePlugin.MCAP if fmt == "mcap" else StoragePlugin.SQLITE3
        store = typestore()
        with Writer(staged, version=9, storage_plugin=plugin) as writer:
            connections: dict[str, Any] = {}
            for topic, msgtype, t_ns, msg in messages:
                conn = connections.get(topic)
                if conn is None:
                    conn = connections[topic] = writer.add_connection(topic, msgtype,
                                                                      typestore=store)
                writer.write(conn, t_ns, store.serialize_cdr(msg, msgtype))
        os.chmod(staged, 0o755 & ~_umask())
        previous = tmp / "previous"
        if out.exists():
            os.rename(out, previous)
        try:
            os.rename(staged, out)
        except OSError:
            if previous.exists():
                os.rename(previous, out)
            raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def open_bag(path: str | os.PathLike) -> Any:
    """An open :class:`rosbags.rosbag2.Reader` on ``path`` (a bag folder, or its
    ``.mcap`` / ``.db3`` file).

    Raises
    ------
    ConfigError
        When ``path`` is missing or not a readable bag.
    """
    require_rosbags()
    from rosbags.rosbag2 import Reader

    p = Path(path)
    if not p.exists():
        raise ConfigError(f"{str(p)!r} does not exist")
    try:
        reader = Reader(p)
        reader.open()
    except Exception as exc:  # rosbags raises several kinds for unreadable files
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ConfigError(f"{str(p)!r} is not a readable ROS 2 bag ({text})") from None
    return reader
