"""The mobility component from the real GDS, against the whole system (`python -m Ground.gds Sim`):
a ground localization and a drive, seen in events and telemetry; bad input refused."""
from fprime_gds.common.testing_fw import predicates

MAP_X, MAP_Y = 4_354_000.0, 1_093_000.0


def test_ground_localized_here_and_a_drive(api):
    # A fast rover, so the paced session drives its metres in seconds.
    api.send_and_assert_command("Rce.mobility.DRIVE_SPEED_M_S_PRM_SET", [2.0])
    api.send_and_assert_command("Rce.mobility.MOB_GROUND_LOCALIZED_HERE", [MAP_X, MAP_Y],
                                timeout=5)
    event = api.assert_event("Rce.mobility.GroundLocalized", timeout=5)
    assert f"map ({MAP_X:.3f}, {MAP_Y:.3f})" in event.get_display_text()
    api.await_telemetry("Rce.mobility.SeedMapX", MAP_X, start=0, timeout=5)
    api.await_telemetry("Rce.mobility.SeedMapY", MAP_Y, start=0, timeout=5)

    # The drive command completes when the rover reaches the waypoint.
    api.clear_histories()
    api.send_and_assert_command("Rce.mobility.MOB_DRIVE_TO_WAYPOINT", [0.0, 6.0], timeout=40)
    api.assert_event("Rce.mobility.DriveStarted", timeout=1)
    done = api.assert_event("Rce.mobility.DriveComplete", timeout=5)
    assert "complete" in done.get_display_text()
    api.await_telemetry("Rce.mobility.EstimateNorthing", 6.0, start=0, timeout=5)
    # 6 m with visual odometry: 5 % of the distance.
    grown = api.await_telemetry("Rce.mobility.PositionUncertainty",
                                predicates.within_range(0.3 - 1e-6, 0.3 + 1e-6), start=0, timeout=5)
    assert grown is not None
    api.await_telemetry("Rce.mobility.DriveStatus", "IDLE", start=0, timeout=5)

    # The separate command zeroes it.
    api.send_and_assert_command("Rce.mobility.MOB_RESET_POSITION_UNCERTAINTY", timeout=5)
    api.assert_event("Rce.mobility.UncertaintyReset", timeout=5)
    api.await_telemetry("Rce.mobility.PositionUncertainty", 0.0, start=0, timeout=5)


def test_bad_result_and_zones_files_are_refused(api, tmp_path):
    api.send_command("Rce.mobility.MOB_APPLY_ONBD_LOCALIZATION", ["loc/missing.json"])
    failed = api.assert_event("Rce.mobility.LocalizationCheckFailed", timeout=5)
    assert "FILE_UNREADABLE" in failed.get_display_text()
    api.assert_event("Rce.mobility.LocalizationRejected", timeout=5)
    api.await_telemetry("Rce.mobility.LastLocStatus", "REJECTED", start=0, timeout=5)

    garbage = tmp_path / "zones.json"
    garbage.write_bytes(b'{"format": "mobility-zones/1", "keep_out": [[NaN]]')
    assert api.uplink_file_and_await_completion(str(garbage), "/zones/bad.json", timeout=120)
    api.send_command("Rce.mobility.MOB_LOAD_ZONES", ["/zones/bad.json"])
    rejected = api.assert_event("Rce.mobility.ZonesRejected", timeout=5)
    assert "/zones/bad.json" in rejected.get_display_text()

    api.send_command("Rce.mobility.MOB_LOAD_ZONES", ["../outside.json"])
    api.assert_event("Rce.mobility.FileNameRejected", timeout=5)
    api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP")        # and it runs on
