"""A command sequence compiled by fprime-seqgen, uplinked by the GDS and run by the sequencer."""
import subprocess
import sys
from pathlib import Path


def compile_sequence(dictionary, text, tmp_path):
    source = tmp_path / "checkout.seq"
    source.write_text(text)
    binary = tmp_path / "checkout.bin"
    seqgen = Path(sys.executable).parent / "fprime-seqgen"
    subprocess.run([str(seqgen), "--dictionary", str(dictionary), str(source), str(binary)],
                   check=True, capture_output=True, text=True)
    return binary


def test_uplink_and_run_sequence(api, gds, tmp_path):
    source = tmp_path / "checkout.seq"
    source.write_text(
        "; a short checkout\n"
        "R00:00:00 Rce.cmdDisp.CMD_NO_OP\n"
        "R00:00:01 Rce.cmdDisp.CMD_NO_OP_STRING \"from a sequence\"\n"
        "R00:00:00.5 Rce.cmdDisp.CMD_TEST_CMD_1 7 0.25 3\n")
    # The GDS compiles the .seq with its dictionary and uplinks the binary.
    assert api.uplink_sequence_and_await_completion(str(source), "/seq/checkout.bin", timeout=30)
    api.send_and_assert_command("Rce.cmdSeq.CS_RUN", ["/seq/checkout.bin", "NO_BLOCK"])
    api.assert_event("Rce.cmdSeq.CS_SequenceComplete", timeout=15)
    api.assert_event("Rce.cmdDisp.NoOpStringReceived", ["from a sequence"], timeout=1)
    api.assert_event("Rce.cmdDisp.TestCmd1Args", [7, 0.25, 3], timeout=1)


def test_corrupt_sequence_is_refused_naming_the_file(api, gds, tmp_path):
    binary = compile_sequence(gds.dictionary, "R00:00:00 Rce.cmdDisp.CMD_NO_OP\n", tmp_path)
    data = bytearray(binary.read_bytes())
    data[-1] ^= 0xFF
    binary.write_bytes(bytes(data))
    assert api.uplink_file_and_await_completion(str(binary), "/seq/bad.bin", timeout=120)
    api.send_command("Rce.cmdSeq.CS_RUN", ["/seq/bad.bin", "BLOCK"])
    event = api.assert_event("Rce.cmdSeq.CS_FileCrcFailure", timeout=10)
    assert "bad.bin" in event.get_display_text()
    api.send_and_assert_command("Rce.cmdDisp.CMD_NO_OP")
