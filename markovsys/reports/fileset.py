"""Writing a report's files as one set: each file whole, the set old or new, never mixed.

A report is several files that belong together (``results.json`` and the
``states.csv`` of the same run). Written in place, a run that fails half-way,
a ``kill -9`` or a full disk would leave a truncated ``results.json`` beside
the previous run's ``states.csv`` (issue 28, item 5). :func:`write_set` writes
them so that cannot happen:

1. Every file's content is made before anything is written: a report that
   fails while it formats or draws touches nothing.
2. Every file is written to a temporary name in the folder
   (``.<name>.<pid>-<token>.tmp``, created exclusively, so never through a
   link) and flushed to the disk (``fsync``). A failure here (a full disk, a
   read-only folder) removes the temporary files; the previous set is as it
   was.
3. Then the set is swapped in: the previous manifest is removed, each file
   is renamed over its name (``os.replace``: a rename replaces a symbolic
   link itself, it never writes through it to its target), the files of the
   previous set that the new one does not have are removed, and the new
   manifest is renamed in last.

The manifest (``<kind>.sha256``, e.g. ``results.sha256``) lists the SHA-256
of every file of the set in the format of ``sha256sum``, so
``sha256sum -c results.sha256`` (or :func:`check_set`) tells a reader whether
the folder holds one whole set. Step 3 does no writing that could fail for
lack of space, only renames; a process killed during it (a window of a few
renames) leaves no manifest, which a reader takes as "no whole set here".
POSIX gives no rename of several files at once, so this is the strongest
promise a folder of fixed names allows: each file is always whole, and the
manifest says whether they are one set.

Files that are not the report's (``evaluation.log``, a user's notes) are
never touched; a file of the previous set is removed only if that set's
manifest lists it. A writer killed in step 2 leaves its temporary files; the
next write removes those older than :data:`STALE_TEMP_S` whose process is gone
(:func:`remove_stale_temps`).

References
----------
.. [POSIX-rename] The Open Group Base Specifications, ``rename()``: "If the
   link named by the new argument exists, it shall be removed and old
   renamed to new"; the replacement is atomic for other processes.
"""

from __future__ import annotations

import hashlib
import os
import re
import secrets
import time
from typing import Mapping

from ..errors import MarkovsysError

__all__ = ["write_set", "check_set", "read_manifest", "remove_stale_temps", "MANIFEST_SUFFIX",
           "STALE_TEMP_S"]

#: The manifest of a set is ``<kind><MANIFEST_SUFFIX>`` in the folder.
MANIFEST_SUFFIX = ".sha256"

_TMP_SUFFIX = ".tmp"

#: A temporary file of :func:`write_set`: ``.<name>.<pid>-<8 hex digits>.tmp``.
_TMP_NAME = re.compile(r"\.(?P<name>.+)\.(?P<pid>\d+)-[0-9a-f]{8}\.tmp")

#: A temporary file older than this [s] whose writer is not running is a killed
#: writer's, and the next write removes it (a live writer renames its files within
#: moments; the age also spares the files of a writer on another machine sharing the folder).
STALE_TEMP_S = 3600.0


def _temp_path(folder: str, name: str) -> tuple[str, int]:
    """A new file ``.<name>.<pid>-<token>.tmp`` in ``folder``, created exclusively (``O_EXCL``
    refuses an existing name or link) with the mode a plain ``open`` gives (``0o666`` less
    the umask); returns its path and descriptor."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    while True:
        path = os.path.join(folder, f".{name}.{os.getpid()}-{secrets.token_hex(4)}{_TMP_SUFFIX}")
        try:
            return path, os.open(path, flags, 0o666)
        except FileExistsError:
            continue


def _bytes(content: str | bytes) -> bytes:
    """The bytes of a file: text as :func:`open` in text mode writes it (UTF-8, ``\\n`` as
    the platform's line end), bytes as they are."""
    if isinstance(content, str):
        if os.linesep != "\n":
            content = content.replace("\n", os.linesep)
        return content.encode("utf-8")
    return bytes(content)


def _write_temp(folder: str, name: str, data: bytes) -> str:
    """Write ``data`` to a new temporary file of ``folder``, flushed to the disk; its path."""
    path, fd = _temp_path(folder, name)
    try:
        with open(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        _remove(path)
        raise
    return path


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True  # another user's process, or not a pid to ask about: keep its files
    return True


def remove_stale_temps(folder: str | os.PathLike, now: float | None = None) -> list[str]:
    """Remove the temporary files of writers killed before they renamed them: the names of
    :func:`write_set`'s temporary files, older than :data:`STALE_TEMP_S`, whose process
    is not running. Returns the names removed; any other file is left alone."""
    folder = os.fspath(folder)
    now = time.time() if now is None else now
    removed: list[str] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = _TMP_NAME.fullmatch(entry.name)
        if m is None or not entry.is_file(follow_symlinks=False):
            continue
        try:
            old = now - entry.stat(follow_symlinks=False).st_mtime > STALE_TEMP_S
        except OSError:
            continue
        if old and not _running(int(m.group("pid"))):
            _remove(entry.path)
            removed.append(entry.name)
    return removed


def _remove_all(temps: Mapping[str, str]) -> None:
    for path in temps.values():
        _remove(path)


def _check_name(name: str) -> None:
    if not name or os.path.basename(name) != name or name in (".", "..") or name.startswith("."):
        raise ValueError(f"not a plain file name for a report: {name!r}")


def manifest_text(digests: Mapping[str, bytes]) -> str:
    """The ``sha256sum`` lines of a set: ``<hex digest>  <name>``, in writing order."""
    return "".join(f"{hashlib.sha256(data).hexdigest()}  {name}\n"
                   for name, data in digests.items())


def read_manifest(folder: str | os.PathLike, kind: str) -> dict[str, str] | None:
    """``{name: sha256 hex}`` of the set ``kind`` in ``folder``; ``None`` without a manifest."""
    path = os.path.join(os.fspath(folder), kind + MANIFEST_SUFFIX)
    try:
        with open(path, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except FileNotFoundError:
        return None
    out = {}
    for line in lines:
        digest, sep, name = line.partition("  ")
        if sep and len(digest) == 64 and name and os.path.basename(name) == name:
            out[name] = digest
    return out


def check_set(folder: str | os.PathLike, kind: str) -> bool:
    """Whether ``folder`` holds one whole set ``kind``: its manifest is there and every file
    it lists has the listed SHA-256 (what ``sha256sum -c <kind>.sha256`` checks)."""
    listed = read_manifest(folder, kind)
    if not listed:
        return False
    for name, digest in listed.items():
        try:
            with open(os.path.join(os.fspath(folder), name), "rb") as fh:
                if hashlib.sha256(fh.read()).hexdigest() != digest:
                    return False
        except OSError:
            return False
    return True


def _fsync_folder(folder: str) -> None:
    """Flush the folder's entries (the renames) where the platform allows it."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_set(what: str, out_dir: str | os.PathLike, kind: str, contents: Mapping[str, str | bytes]
              ) -> dict[str, str]:
    """Write ``contents`` (file name -> text or bytes) into ``out_dir`` as one set.

    See the module's description for the order of the steps and what a reader
    sees at each one.

    Parameters
    ----------
    what : str
        What is written, for the error message (``"the report"``).
    out_dir : path
        The folder (created if needed).
    kind : str
        The name of the set: its manifest is ``<kind>.sha256``.
    contents : mapping of str to str or bytes
        Every file of the set, by plain file name, in writing order.

    Returns
    -------
    dict
        File name -> path, in the order of ``contents`` (the manifest not among them).

    Raises
    ------
    MarkovsysError
        ``cannot write <what> into <out_dir>: <reason>``; the folder's previous
        set is then untouched.

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> files = write_set("the notes", folder, "notes", {"a.txt": "one\\n", "b.bin": b"2"})
    >>> sorted(os.listdir(folder)), check_set(folder, "notes")
    (['a.txt', 'b.bin', 'notes.sha256'], True)
    """
    for name in contents:
        _check_name(name)
    out_dir = os.fspath(out_dir)
    manifest = kind + MANIFEST_SUFFIX
    if manifest in contents:
        raise ValueError(f"{manifest!r} is the set's manifest, not one of its files")
    temps: dict[str, str] = {}
    final = os.path.join(out_dir, manifest)
    try:
        os.makedirs(out_dir, exist_ok=True)
        remove_stale_temps(out_dir)
        written = {}
        for name, content in contents.items():
            written[name] = _bytes(content)
            temps[name] = _write_temp(out_dir, name, written[name])
        temps[manifest] = _write_temp(out_dir, manifest, _bytes(manifest_text(written)))
        previous = read_manifest(out_dir, kind) or {}
        # the swap: renames only; until the new manifest is in, no whole set is claimed
        _remove(final)
        for name in contents:
            os.replace(temps.pop(name), os.path.join(out_dir, name))
        for name in previous:
            if name not in contents and name != manifest:
                _remove(os.path.join(out_dir, name))
        os.replace(temps.pop(manifest), final)
    except OSError as exc:
        _remove_all(temps)
        raise MarkovsysError(f"cannot write {what} into {out_dir}: "
                             f"{exc.strerror or exc}") from None
    except BaseException:  # an interrupt: the files not yet renamed go, the manifest too
        _remove_all(temps)
        raise
    _fsync_folder(out_dir)
    return {name: os.path.join(out_dir, name) for name in contents}
