"""Mapping the file names of file transfers onto a deployment's storage root.

The storage root plays the role of the flight computer's file system: a name is
always resolved *inside* it, never on the host. Two policies for absolute names:

- "root" (default): "/seq/a.bin" means <root>/seq/a.bin, as if the root were "/"
  (a chroot). This is what the GDS needs: its default uplink destination is
  "/" + the file's base name.
- "reject": an absolute name is refused, only relative names are accepted.

Either way a name is refused if it is empty, holds a NUL, climbs out of the root
with "..", resolves outside the root through a symbolic link, or names the root
itself.
"""
from __future__ import annotations

import os
import posixpath
from pathlib import Path

ABSOLUTE_POLICIES = ("root", "reject")


class PathRejected(ValueError):
    """A file name cannot be mapped into the storage root; the message is the reason."""


def resolve(root: Path, name: str, absolute: str = "root") -> Path:
    """The host path of `name` inside `root` (symbolic links resolved)."""
    if absolute not in ABSOLUTE_POLICIES:
        raise ValueError(f"absolute path policy {absolute!r} is not one of {ABSOLUTE_POLICIES}")
    if not name:
        raise PathRejected("empty file name")
    if "\0" in name:
        raise PathRejected("file name holds a NUL byte")
    if name.startswith("/"):
        if absolute == "reject":
            raise PathRejected(
                "absolute path (only names relative to the storage root are accepted)")
        name = name.lstrip("/")
    if name.endswith("/"):
        raise PathRejected("names a directory")
    relative = posixpath.normpath(name)
    if relative == ".." or relative.startswith("../"):
        raise PathRejected("'..' escapes the storage root")
    if relative == ".":
        raise PathRejected("names the storage root itself")
    real_root = os.path.realpath(root)
    real = os.path.realpath(os.path.join(real_root, *relative.split("/")))
    if not real.startswith(real_root + os.sep):
        raise PathRejected("resolves outside the storage root (symbolic link)")
    return Path(real)
