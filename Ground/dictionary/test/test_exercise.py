"""`test`: every command of the Sim system's dictionary exercised in virtual time, and what the
tool reports when a command crashes, hangs, refuses a valid value, accepts a malformed packet,
leaves the system deaf, needs set-up it was not given, or disagrees with its dictionary."""
import json

import pytest

from Fw.component import CMD_OK, CMD_VALIDATION_ERROR
from Ground.dictionary import setup_table
from Ground.dictionary.__main__ import main
from Ground.dictionary.exercise import exercise
from Ground.dictionary.load import load
from Ground.dictionary.setup_table import Before, NotExercised, SetUp
from Svc.CmdDispatcher.CmdDispatcher import CmdDispatcher


@pytest.fixture(scope="module")
def sim_report(tmp_path_factory, project_dictionary):
    out = tmp_path_factory.mktemp("test") / "report.json"
    status = main(["test", "--system", "Sim", "--no-progress", "--json", str(out)])
    return status, json.loads(out.read_text())


def rows(report):
    return {row["name"]: row for row in report["commands"]}


def cases(row):
    return {case["label"]: case for case in row["cases"]}


def test_sim_system_every_command_exercised(sim_report, project_dictionary):
    status, report = sim_report
    dictionary = load(project_dictionary)
    by_name = rows(report)
    # Every command of the dictionary is exercised, or listed in the table with its reason.
    assert set(by_name) == set(dictionary.commands)
    for name, row in by_name.items():
        assert row["exercised"] or (row.get("listed") and row["reason"]), name
    s = report["summary"]
    assert s["exercised"] + s["listed_not_exercised"] == s["commands"] == len(dictionary.commands)
    assert s["not_exercised"] == 0
    # The project's own system passes its own dictionary's test.
    assert report["findings"] == [] and report["ok"] and status == 0
    assert report["registered_not_in_dictionary"] == [] and report["stale_setup"] == []
    for name, row in by_name.items():
        if not row["exercised"]:
            continue
        c = cases(row)
        assert c["nominal"]["response"] == "OK", name
        assert c["one byte long"]["response"] == "FORMAT_ERROR"
        # Short of its opcode, the dispatcher answers as F Prime's does: VALIDATION_ERROR.
        assert c["one byte short"]["response"] in ("FORMAT_ERROR", "VALIDATION_ERROR")
        assert c["one byte short"]["verdict"] == "refused as expected", name
        assert row["noop_after"] and all(row["noop_after"].values()), name
    # Relayed HBS commands are exercised through the RCE's hub and the serial line.
    hbs = [r for n, r in by_name.items() if n.startswith("Hbs.")]
    assert hbs and all(r["exercised"] or r.get("listed") for r in hbs)
    assert sum(r["exercised"] for r in hbs) > len(hbs) - 3   # only the localizer's runs listed
    assert set(by_name["Rce.cmdSeq.CS_RUN"]["noop_after"]) == {"Rce.cmdDisp.CMD_NO_OP",
                                                               "Hbs.cmdDisp.CMD_NO_OP"}


def test_sim_cases_cover_each_argument_type(sim_report):
    by_name = rows(sim_report[1])
    test_cmd = cases(by_name["Hbs.cmdDisp.CMD_TEST_CMD_1"])
    for label in ("arg1 = I32 min", "arg1 = I32 max", "arg2 = F32 -max", "arg2 = F32 max",
                  "arg2 = F32 smallest", "arg3 = U8 max"):
        assert test_cmd[label]["verdict"] == "accepted", label
    assert {test_cmd[s]["kind"] for s in ("arg2 = NaN", "arg2 = +inf", "arg2 = -inf")} == {"special"}
    run = cases(by_name["Rce.cmdSeq.CS_RUN"])
    assert run["block = constant NO_BLOCK"]["verdict"] == "accepted"
    assert run["block: enum value 2 (no constant)"]["response"] == "FORMAT_ERROR"
    assert run["fileName = empty string"]["verdict"] == "refused as declared"
    assert "CS_FileReadError" in run["fileName = empty string"]["detail"]
    echo = cases(by_name["Rce.cmdDisp.CMD_NO_OP_STRING"])
    assert echo["arg1 = 40-byte string (max size)"]["verdict"] == "accepted"
    assert echo["arg1: 41-byte string (over max size 40)"]["response"] == "FORMAT_ERROR"
    events = [e["name"] for e in echo["nominal"]["events"]]
    assert events == ["Rce.cmdDisp.NoOpStringReceived"]
    filters = cases(by_name["Rce.eventManager.SET_EVENT_FILTER"])
    assert sum(1 for label in filters if label.startswith("filterLevel = constant")) >= 5
    # Set-up from the table: CS_STEP steps a sequence it was given, on both ends of the hub.
    assert "CS_START first" in by_name["Rce.cmdSeq.CS_STEP"]["setup"]
    assert cases(by_name["Hbs.fileDownlink.SendFile"])["nominal"]["response"] == "OK"
    probes = {p["label"]: p for p in sim_report[1]["probes"]}
    assert all(p["verdict"] == "refused as expected" for p in probes.values())
    assert probes["an empty packet"]["response"] == "VALIDATION_ERROR"
    assert any(p["response"] == "INVALID_OPCODE" and "Hbs." in label for label, p in probes.items())


def test_readable_report(project_dictionary, capsys):
    assert main(["test", "--only", "Hbs.cmdDisp.CMD_NO_OP*", "--no-progress", "--verbose"]) == 0
    out = capsys.readouterr().out
    assert "commands exercised: 2 / 2" in out and "findings: none" in out
    assert "Hbs.cmdDisp.CMD_NO_OP_STRING" in out and "arg1 = empty string" in out


@pytest.fixture(scope="module")
def first_booted(tmp_path_factory):
    """One first boot's storage, which the direct runs below start their systems from (each
    run through main() above and below makes its own, as the tool does)."""
    from Ground.dictionary.session import first_boot
    return first_boot(tmp_path_factory.mktemp("first-boot"))


@pytest.fixture
def run(project_dictionary, first_booted):
    def run_(only, **kwargs):
        return exercise(load(kwargs.pop("dictionary", project_dictionary)), only=only,
                        template=first_booted, **kwargs)
    return run_


def findings(report, cls):
    return [f for f in report["findings"] if f["class"] == cls]


def test_crash_is_reported(project_dictionary, monkeypatch, tmp_path, capsys):
    def crashing(self, opCode, cmdSeq, arg1, arg2, arg3):
        if arg3 == 255:
            raise ZeroDivisionError("a handler bug")
        self.cmdResponse_out(opCode, cmdSeq, CMD_OK)
    monkeypatch.setattr(CmdDispatcher, "CMD_TEST_CMD_1_cmdHandler", crashing)
    out = tmp_path / "report.json"
    assert main(["test", "--only", "*.CMD_TEST_CMD_1", "--no-progress", "--json", str(out)]) == 1
    printed = capsys.readouterr().out
    assert "Findings" in printed and "CRASH" in printed and "[arg3 = U8 max]" in printed
    report = json.loads(out.read_text())
    crashes = findings(report, "crash")
    assert {(f["command"], f["case"]) for f in crashes} == {
        ("Rce.cmdDisp.CMD_TEST_CMD_1", "arg3 = U8 max"), ("Hbs.cmdDisp.CMD_TEST_CMD_1", "arg3 = U8 max")}
    assert "ZeroDivisionError: a handler bug" in crashes[0]["detail"]
    assert not report["ok"]
    # The deployments survived it: NO_OP still answered.
    assert all(all(r["noop_after"].values()) for r in report["commands"])


def test_valid_boundary_value_refused_is_a_contradiction(run, monkeypatch):
    def narrow(self, opCode, cmdSeq, arg1, arg2, arg3):
        if arg1 == -2**31:
            self.log_WARNING_HI_TooManyCommands(opCode)        # some reason on record
            self.cmdResponse_out(opCode, cmdSeq, CMD_VALIDATION_ERROR)
            return
        self.cmdResponse_out(opCode, cmdSeq, CMD_OK)
    monkeypatch.setattr(CmdDispatcher, "CMD_TEST_CMD_1_cmdHandler", narrow)
    report = run("Rce.cmdDisp.CMD_TEST_CMD_1")
    (finding,) = report["findings"]
    assert finding["class"] == "contradiction" and finding["case"] == "arg1 = I32 min"
    assert "a value its type allows was refused: VALIDATION_ERROR" in finding["detail"]
    assert "TooManyCommands" in finding["detail"]
    # Declaring the narrower domain in the table makes it expected.
    monkeypatch.setitem(setup_table.SETUP, "Svc.CmdDispatcher.CMD_TEST_CMD_1",
                        SetUp("test", refuses={"arg1": "the most negative value is refused"}))
    report = run("Rce.cmdDisp.CMD_TEST_CMD_1")
    assert report["ok"]
    assert cases(report["commands"][0])["arg1 = I32 min"]["verdict"] == "refused as declared"


def test_state_left_by_earlier_cases_is_not_blamed_on_the_value(run, monkeypatch):
    """BUSY after the first string on one system: the value is retried on a fresh one."""
    def once(self, opCode, cmdSeq, arg1):
        busy = getattr(self, "_echoed", False)
        self._echoed = True
        self.cmdResponse_out(opCode, cmdSeq, "BUSY" if busy else CMD_OK)
    monkeypatch.setattr(CmdDispatcher, "CMD_NO_OP_STRING_cmdHandler", once)
    report = run("Rce.cmdDisp.CMD_NO_OP_STRING")
    assert report["ok"], report["findings"]
    row = report["commands"][0]
    assert cases(row)["arg1 = empty string"]["verdict"] == "accepted on a fresh system"
    assert row["sessions"] >= 3


def test_malformed_packet_accepted_is_a_contradiction(run, monkeypatch):
    import Fw.component
    real = Fw.component.deserialize_args

    def lenient(args, buf, what):                   # ignores bytes after the last argument
        for n in range(len(buf), -1, -1):
            try:
                return real(args, buf[:n], what)
            except ValueError:
                continue
        return real(args, buf, what)
    monkeypatch.setattr(Fw.component, "deserialize_args", lenient)
    report = run("Rce.cmdDisp.CMD_NO_OP_STRING")
    bad = findings(report, "contradiction")
    assert [f["case"] for f in bad] == ["one byte long"]
    assert "a malformed packet was accepted (expected FORMAT_ERROR)" in bad[0]["detail"]


def test_hang_is_reported_and_the_system_still_checked(run, monkeypatch):
    monkeypatch.setattr(CmdDispatcher, "CMD_NO_OP_STRING_cmdHandler",
                        lambda self, opCode, cmdSeq, arg1: None)   # never answers
    report = run("Hbs.cmdDisp.CMD_NO_OP_STRING")
    row = report["commands"][0]
    assert not row["exercised"] and row["reason"] == "its nominal case was never answered"
    hangs = findings(report, "hang")
    assert "nominal" in {f["case"] for f in hangs}
    assert all(f["detail"] == "no answer in 30 s" for f in hangs)
    assert all(row["noop_after"].values())       # the relay and both dispatchers still answer
    assert report["summary"]["not_exercised"] == 1


def test_handler_looping_forever_is_a_hang(run, monkeypatch):
    """Virtual time cannot time out a handler that never returns: the wall clock does."""
    from Ground.dictionary import session
    monkeypatch.setattr(session, "WALL_LIMIT_S", 1.0)

    def endless(self, opCode, cmdSeq, arg1, arg2, arg3):
        while arg3 == 255:
            pass
        self.cmdResponse_out(opCode, cmdSeq, CMD_OK)
    monkeypatch.setattr(CmdDispatcher, "CMD_TEST_CMD_1_cmdHandler", endless)
    report = run("Rce.cmdDisp.CMD_TEST_CMD_1")
    (finding,) = report["findings"]
    assert finding["class"] == "hang" and finding["case"] == "arg3 = U8 max"
    assert finding["detail"].startswith("stuck: still computing after 1 s of wall time")
    row = report["commands"][0]
    assert row["exercised"] and cases(row)["one byte long"]["response"] == "FORMAT_ERROR"


def test_system_that_stops_answering_is_reported(run, monkeypatch):
    def forget_everything(self, opCode, cmdSeq, arg1, arg2, arg3):
        self.opcode_ports.clear()
        self.cmdResponse_out(opCode, cmdSeq, CMD_OK)
    monkeypatch.setattr(CmdDispatcher, "CMD_TEST_CMD_1_cmdHandler", forget_everything)
    report = run("Rce.cmdDisp.CMD_TEST_CMD_1")
    deaf = findings(report, "unresponsive")
    assert {f["detail"] for f in deaf} == {"Rce.cmdDisp.CMD_NO_OP was not answered afterwards",
                                          "Hbs.cmdDisp.CMD_NO_OP was not answered afterwards"}
    assert report["commands"][0]["noop_after"] == {"Rce.cmdDisp.CMD_NO_OP": False,
                                                   "Hbs.cmdDisp.CMD_NO_OP": False}


def test_dictionary_that_disagrees_with_the_system(project_dictionary, run, tmp_path):
    """An old or wrong dictionary: an argument the system decodes differently, a command the
    system does not have, a command the system has that the dictionary lacks."""
    data = json.loads(project_dictionary.read_text())
    commands = {c["name"]: c for c in data["commands"]}
    commands["Rce.cmdDisp.CMD_TEST_CMD_1"]["formalParams"][2]["type"] = {
        "name": "U16", "kind": "integer", "size": 16, "signed": False}
    ghost = dict(commands["Rce.cmdDisp.CMD_NO_OP"], name="Rce.cmdDisp.CMD_GHOST", opcode=0x1FF)
    data["commands"] = [c for c in data["commands"] if c["name"] != "Rce.cmdDisp.CMD_CLEAR_TRACKING"]
    data["commands"].append(ghost)
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps(data))
    report = run("Rce.cmdDisp.*", dictionary=wrong)
    got = {(f["class"], f["command"], f["case"]) for f in report["findings"]}
    assert ("contradiction", "Rce.cmdDisp.CMD_TEST_CMD_1", "nominal") in got
    assert ("contradiction", "Rce.cmdDisp.CMD_GHOST", "nominal") in got
    assert ("served but not in the dictionary", None, None) in got
    details = " ".join(f["detail"] for f in report["findings"])
    assert "answered FORMAT_ERROR" in details and "answered INVALID_OPCODE" in details
    assert "opcode 0x103 is registered" in details
    assert report["registered_not_in_dictionary"] == ["0x103"]


def test_command_needing_set_up_it_was_not_given(run, monkeypatch):
    monkeypatch.delitem(setup_table.SETUP, "Svc.PrmDb.PRM_COMMIT_STAGED")
    report = run("Rce.prmDb.PRM_COMMIT_STAGED")
    (finding,) = report["findings"]
    assert finding["class"] == "nominal refused" and finding["case"] == "nominal"
    assert finding["detail"].startswith("VALIDATION_ERROR (Rce.prmDb.PrmDbFileLoadInvalidAction")


def test_listed_command_is_reported_with_its_reason_not_run(run, monkeypatch):
    monkeypatch.setitem(setup_table.SETUP, "Rce.cmdDisp.CMD_NO_OP_STRING",
                        NotExercised("needs the flight hardware"))
    report = run("Rce.cmdDisp.CMD_NO_OP*")
    row = rows(report)["Rce.cmdDisp.CMD_NO_OP_STRING"]
    assert row["listed"] and row["reason"] == "needs the flight hardware" and row["cases"] == []
    assert report["ok"]
    assert report["summary"]["exercised"] == 1 and report["summary"]["listed_not_exercised"] == 1


def test_failed_set_up_means_not_exercised(run, monkeypatch):
    monkeypatch.setitem(setup_table.SETUP, "Svc.CmdDispatcher.CMD_NO_OP_STRING",
                        SetUp("broken", before=(Before("CMD_TEST_CMD_1", (1, 2.0, 300)),)))
    report = run("Rce.cmdDisp.CMD_NO_OP_STRING")
    (finding,) = report["findings"]
    assert finding["class"] == "not exercised"
    assert "300 is out of range for U8" in finding["detail"]
    assert report["summary"]["not_exercised"] == 1


def test_stale_set_up_entry_is_listed(run, monkeypatch):
    monkeypatch.setitem(setup_table.SETUP, "Svc.CmdDispatcher.CMD_RENAMED_LONG_AGO", SetUp("old"))
    monkeypatch.setitem(setup_table.SETUP, "Rce.cmdDisp.CMD_GONE", SetUp("old"))
    monkeypatch.setitem(setup_table.SETUP, "Components.Elsewhere.CMD_X", SetUp("other system"))
    report = run("Rce.cmdDisp.CMD_NO_OP")
    assert report["stale_setup"] == ["Rce.cmdDisp.CMD_GONE", "Svc.CmdDispatcher.CMD_RENAMED_LONG_AGO"]


def test_prepare_writes_a_file_in_the_deployment_storage(project_dictionary, run, monkeypatch):
    """A prepare function runs after the set-up commands, given the deployment's storage; a
    failing one means the command is not exercised, with the reason."""
    from Ground.dictionary.exercise import compile_text
    binary = compile_text("R00:00:00 Rce.cmdDisp.CMD_NO_OP\n", project_dictionary)
    seen = []

    def prepare(storage):
        seen.append(storage.name)
        (storage / "made").mkdir()
        (storage / "made" / "seq.bin").write_bytes(binary)
    monkeypatch.setitem(setup_table.SETUP, "Svc.CmdSequencer.CS_VALIDATE", SetUp(
        "test", before=(Before("CS_AUTO"),), prepare=prepare,
        nominal={"fileName": "made/seq.bin"}, refuses={"fileName": "a file"}))
    report = run("Rce.cmdSeq.CS_VALIDATE")
    assert report["ok"] and seen and set(seen) == {"Rce"}
    nominal = cases(report["commands"][0])["nominal"]
    assert any(e["name"] == "Rce.cmdSeq.CS_SequenceValid" and "made/seq.bin" in e["text"]
               for e in nominal["events"])

    def failing(storage):
        raise OSError("disk full")
    monkeypatch.setitem(setup_table.SETUP, "Svc.CmdSequencer.CS_VALIDATE",
                        SetUp("test", prepare=failing))
    report = run("Rce.cmdSeq.CS_VALIDATE")
    assert report["findings"][0]["class"] == "not exercised"
    assert "set-up preparation failed: OSError: disk full" in report["findings"][0]["detail"]


def test_bad_input(tmp_path, capsys):
    assert main(["test", "--dictionary", str(tmp_path / "none.json"), "--no-progress"]) == 2
    assert "none.json: file: no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        main(["test", "--system", "Rce"])
    assert exit_.value.code == 2
    assert "only Sim runs in Ground.simulation" in capsys.readouterr().err


def test_set_up_sequences_compile_against_the_dictionary(cpp_dictionary, project_dictionary):
    """The table's staged sequences: .seq with fprime-seqgen (CS_RUN's in the Sim test), Fpy
    with fprime-fpyc."""
    from Ground.dictionary.exercise import SetUpFailed, compile_text
    fpy = compile_text("Ref.signalGen.SignalGen_Toggle()\n", cpp_dictionary, ".fpy")
    assert len(fpy) > 12
    with pytest.raises(SetUpFailed, match="Unknown name"):
        compile_text("Ref.signalGen.SignalGen_Nope()\n", cpp_dictionary, ".fpy")
    with pytest.raises(SetUpFailed, match="does not compile"):
        compile_text("R00:00:00 Rce.cmdDisp.CMD_NOPE\n", project_dictionary)


def test_set_up_across_instances_and_deployments(run, monkeypatch):
    """A set-up command of another instance (by its dictionary name), a file put in another
    deployment's storage."""
    from Ground.dictionary.setup_table import Staged
    monkeypatch.setitem(setup_table.SETUP, "Rce.fileDownlink.SendFile", SetUp(
        "test", before=(Before("Rce.prmDb.PRM_SAVE_FILE"),),       # writes PrmDb.dat
        nominal={"sourceFileName": "PrmDb.dat", "destFileName": "copy.dat"},
        refuses=setup_table._FILE_ARGS))
    monkeypatch.setitem(setup_table.SETUP, "Rce.hbsFileSend.SendFile", SetUp(
        "test", files=(Staged("elsewhere/a.bin", data=b"abc", deployment="Hbs"),),
        nominal={"sourceFileName": "elsewhere/a.bin", "destFileName": "copy.bin"}))
    report = run("Rce.*.SendFile")
    assert [f["command"] for f in report["findings"]] == ["Rce.hbsFileSend.SendFile"]
    (finding,) = report["findings"]
    assert finding["class"] == "nominal refused" and "FileOpenError" in finding["detail"]


def test_fresh_systems_start_from_the_first_boot(tmp_path):
    from Ground.dictionary.session import Session, first_boot
    template = first_boot(tmp_path)
    assert {p.name for p in template.iterdir()} >= {"Rce", "Hbs"}
    (template / "Rce" / "marker").write_text("left by the first boot")
    session = Session(tmp_path, template)
    try:
        assert (session.storage("Rce") / "marker").read_text() == "left by the first boot"
        assert session.send(b"", 0, 1.0).response == "VALIDATION_ERROR"
    finally:
        session.close()
    assert not session.dir.exists() and template.exists()
