"""An Fpy sequence compiled by fprime-fpyc, uplinked through the real GDS and run by the
RCE's Fpy sequencer with RUN ... BLOCK."""
import subprocess
import sys
from pathlib import Path

SOURCE = """\
for i in 0 .. 2:
    Rce.cmdDisp.CMD_NO_OP_STRING("fpy through the GDS")
if Rce.cmdDisp.CommandsDispatched > 0:
    Rce.cmdDisp.CMD_TEST_CMD_1(7, 0.25, 3)
"""


def test_uplink_and_run_fpy_sequence(api, gds, tmp_path):
    source = tmp_path / "gds.fpy"
    source.write_text(SOURCE)
    binary = tmp_path / "gds.bin"
    fpyc = Path(sys.executable).parent / "fprime-fpyc"
    subprocess.run([str(fpyc), "-d", str(gds.dictionary), str(source), "-o", str(binary)],
                   check=True, capture_output=True, text=True)
    assert api.uplink_file_and_await_completion(str(binary), "/seq/gds.bin", timeout=120)
    api.send_and_assert_command("Rce.fpySeq.RUN", ["/seq/gds.bin", "BLOCK"], timeout=30)
    api.assert_event("Rce.fpySeq.SequenceDone", timeout=5)
    events = api.get_event_test_history().retrieve()
    received = [e for e in events if e.get_template().get_full_name()
                == "Rce.cmdDisp.NoOpStringReceived"]
    assert len(received) == 2
    api.assert_event("Rce.cmdDisp.TestCmd1Args", [7, 0.25, 3], timeout=1)
