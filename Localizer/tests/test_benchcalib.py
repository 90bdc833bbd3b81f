"""The calibration of DEM_LIFT_CONTRAST_MIN: its rule, and its quick mode end to end."""
import json

from Localizer import match
from Localizer.benchcalib import CANDIDATES, candidate_table, choose, main
from Localizer.synthetic.realistic import cached_case


def _rec(candidate, error_m, quality, ambiguous):
    return {"candidate": candidate, "error_m": error_m, "quality": quality, "ambiguous": ambiguous,
            "uncertainty_m": 1.0}


def test_the_smallest_candidate_that_keeps_the_margin_is_chosen():
    records = [_rec(0.5, 1.08, 0.21, False), _rec(0.5, 0.1, 0.5, False),    # a wrong answer above 0.12
               _rec(0.6, 1.08, 0.0, True), _rec(0.6, 0.1, 0.5, False),
               _rec(0.7, 1.08, 0.0, True), _rec(0.7, 0.1, 0.0, True)]
    rows = candidate_table(records, threshold=0.15)
    assert [row["margin_met"] for row in rows] == [False, True, True]
    assert rows[0]["wrong_unflagged"] == 1 and rows[1]["right_unflagged"] == 1
    assert choose(rows) == 0.6
    assert choose([dict(row, margin_met=False) for row in rows]) == 0.7  # none met: the strictest


def test_quick_calibration_runs_and_each_record_is_the_public_match_with_that_value(tmp_path):
    assert main(["--quick", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "calibration.json").read_text())
    assert [row["candidate"] for row in data["rows"]] == list(CANDIDATES)
    assert all(row["cases"] == 2 for row in data["rows"]) and data["chosen"] in CANDIDATES
    records = [json.loads(line) for line in (tmp_path / "calibration.jsonl").read_text().splitlines()]
    assert len(records) == 2 * len(CANDIDATES)
    first = records[0]
    case = cached_case(first["kind"], first["index"], split="calibration", sun_set=first["set"],
                       search_radius_m=15.0)
    r = match(case.orbital, case.ortho, prior=case.prior, search_radius_m=15.0,
              dem_lift_contrast_min=first["candidate"])
    assert r.quality == first["quality"] and r.ambiguous == first["ambiguous"]
