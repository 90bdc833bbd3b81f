"""Every test an SDD's requirements table names exists (so the tables cannot rot)."""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SDDS = sorted(ROOT.glob("*/*/docs/sdd.md")) + [ROOT / "Deployment" / "README.md"]
DEFINED = set()
for path in ROOT.glob("**/test*.py"):
    if ".venv" in path.parts:
        continue
    DEFINED.add(path.stem)  # a table may name a test module (test_X.py::...)
    DEFINED.update(re.findall(r"^\s*def (test_\w+)", path.read_text(), re.M))


def named_tests(sdd: Path) -> set[str]:
    rows = [line for line in sdd.read_text().splitlines()
            if line.startswith("|") and re.match(r"\|\s*[A-Z]+-\d+", line)]
    names = set()
    for row in rows:
        names.update(re.findall(r"\b(test_\w+)", row))
    return names


@pytest.mark.parametrize("sdd", SDDS, ids=[str(p.relative_to(ROOT)) for p in SDDS])
def test_requirements_name_existing_tests(sdd):
    names = named_tests(sdd)
    assert names, f"{sdd}: no requirement names a test"
    missing = sorted(n for n in names if n not in DEFINED)
    assert missing == [], f"{sdd} names tests that do not exist: {missing}"
