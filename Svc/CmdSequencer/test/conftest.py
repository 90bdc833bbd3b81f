"""Fixtures shared by the CmdSequencer tests: the Rce dictionary and fprime-seqgen."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from Ground.build import build, dictionary_path


@pytest.fixture(scope="session")
def dictionary() -> Path:
    """The Rce deployment's GDS dictionary, built from the current FPP model."""
    build(["Rce"], quiet=True)
    return dictionary_path("Rce")


@pytest.fixture(scope="session")
def opcodes(dictionary) -> dict[str, int]:
    """Opcodes by mnemonic, as the GDS knows them (never written by hand)."""
    data = json.loads(dictionary.read_text())
    return {command["name"]: command["opcode"] for command in data["commands"]}


@pytest.fixture(scope="session")
def seqgen(dictionary, tmp_path_factory):
    """compile(text, timebase=None) -> bytes: a .seq text compiled by the real fprime-seqgen
    (each distinct text once per session: one run takes a few tenths of a second)."""
    tool = Path(sys.executable).parent / "fprime-seqgen"
    folder = tmp_path_factory.mktemp("seqgen")
    cache: dict[tuple[str, str | None], bytes] = {}

    def compile_(text: str, timebase: str | None = None) -> bytes:
        key = (text, timebase)
        if key not in cache:
            number = len(cache)
            source = folder / f"s{number}.seq"
            output = folder / f"s{number}.bin"
            source.write_text(text)
            command = [str(tool), "--dictionary", str(dictionary), str(source), str(output)]
            if timebase is not None:
                command[1:1] = ["-t", timebase]
            result = subprocess.run(command, capture_output=True, text=True)
            assert result.returncode == 0, f"fprime-seqgen failed:\n{result.stdout}{result.stderr}"
            cache[key] = output.read_bytes()
        return cache[key]
    return compile_
