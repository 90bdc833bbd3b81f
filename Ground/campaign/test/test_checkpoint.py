"""A forked trial's own copy of the storage (Ground/campaign/checkpoint.py): the same tree as
the zygote's, byte for byte, with the modes and times the deployments read."""
import os
import shutil

import pytest

from Ground.campaign import checkpoint


def tree(root):
    """Every entry under `root`: (kind, mode, mtime in ns, size, content or link target)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            path = os.path.join(dirpath, name)
            info = os.lstat(path)
            if os.path.islink(path):
                what = ("link", os.readlink(path))
            elif os.path.isdir(path):
                what = ("dir", None)
            else:
                with open(path, "rb") as handle:
                    what = ("file", handle.read())
            out[os.path.relpath(path, root)] = (what, info.st_mode, info.st_mtime_ns, info.st_size)
    return out


@pytest.fixture
def storage(tmp_path):
    root = tmp_path / "storage"
    (root / "Hbs" / "program" / "pkg").mkdir(parents=True)
    (root / "Rce" / ".helo").mkdir(parents=True)
    (root / "Hbs" / "program" / "pkg" / "a.py").write_text("print('a')\n")
    (root / "Rce" / "big.bin").write_bytes(bytes(range(256)) * 400)
    (root / "Rce" / ".helo" / "journal").write_bytes(b"")
    (root / "Rce" / "ro").write_text("read only")
    (root / "Rce" / "ro").chmod(0o444)
    os.symlink("big.bin", root / "Rce" / "alias")
    # Times a sender compares (size, mtime_ns): odd nanoseconds that a coarse copy would lose.
    os.utime(root / "Rce" / "big.bin", ns=(1_700_000_000_123_456_789, 1_700_000_000_987_654_321))
    os.utime(root / "Hbs" / "program", ns=(1_600_000_000_000_000_001, 1_600_000_000_000_000_003))
    return root


def test_the_trials_copy_of_the_storage_equals_the_original_and_a_copytree(storage, tmp_path):
    checkpoint.copy_storage(storage, tmp_path / "fast")
    shutil.copytree(storage, tmp_path / "plain", symlinks=True)
    assert tree(tmp_path / "fast") == tree(storage) == tree(tmp_path / "plain")


def test_without_cp_the_copy_falls_back_to_copytree(storage, tmp_path, monkeypatch):
    monkeypatch.setattr(checkpoint.shutil, "which", lambda name: None)
    checkpoint.copy_storage(storage, tmp_path / "copy")
    assert tree(tmp_path / "copy") == tree(storage)


def test_a_copy_that_cp_cannot_finish_is_made_again_by_copytree(storage, tmp_path, monkeypatch):
    # A cp that stops half-way (a partial tree, a failing status): its leftovers are removed
    # and the copy made again.
    fake = tmp_path / "cp"
    fake.write_text('#!/bin/sh\nmkdir -p "$4" && echo partial > "$4/partial"\nexit 1\n')
    fake.chmod(0o755)
    monkeypatch.setattr(checkpoint.shutil, "which", lambda name: str(fake))
    checkpoint.copy_storage(storage, tmp_path / "copy")
    assert tree(tmp_path / "copy") == tree(storage)
