"""`check-sequences`: the project's sequence library against its dictionary and against one
built from the model with a command removed; the same rules and messages as the dry run."""
import json
import shutil
import textwrap

import pytest

from Fw.model import PROJECT_ROOT
from Ground.dictionary.__main__ import main
from Ground.dictionary.load import load
from Ground.dictionary.sequences import check_sequences
from Ground.dictionary.test.conftest import sim_dictionary
from Ground.dryrun import SequenceInvalid, parse, validate

SEQUENCES = PROJECT_ROOT / "Sequences"
NO_OP_STRING = ("    @ Does nothing but echo a string\n"
                "    async command CMD_NO_OP_STRING(\n"
                "      arg1: string size 40 @< The string to echo\n"
                "    ) opcode 0x01 priority 10\n")


@pytest.fixture(scope="module")
def without_no_op_string(tmp_path_factory):
    """The Sim dictionary of the model with CMD_NO_OP_STRING removed (from RCE and HBS)."""
    tmp = tmp_path_factory.mktemp("removed")
    return sim_dictionary(tmp, {"Svc/CmdDispatcher/CmdDispatcher.fpp": [(NO_OP_STRING, "")]})


def line_of(path, text):
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


def test_library_checks_against_its_dictionary(project_dictionary, tmp_path, capsys):
    report = tmp_path / "seq.json"
    assert main(["check-sequences", str(project_dictionary), str(SEQUENCES),
                 "--json", str(report)]) == 0
    data = json.loads(report.read_text())
    checked = sorted(p.name for pattern in ("*.seq", "*.fpy") for p in SEQUENCES.glob(pattern))
    assert sorted(r["path"].rsplit("/", 1)[-1] for r in data["sequences"]) == checked
    assert data["summary"] == {"checked": len(checked), "ok": len(checked), "broken": 0}
    assert "Hbs.cmdDisp.CMD_NO_OP_STRING" in next(
        r for r in data["sequences"] if r["path"].endswith("checkout.seq"))["commands"]
    assert f"{len(checked)} checked, {len(checked)} ok, 0 broken" in capsys.readouterr().out


def test_removed_command_breaks_a_sequence_and_names_the_line(without_no_op_string,
                                                              project_dictionary, tmp_path, capsys):
    checkout = SEQUENCES / "checkout.seq"
    report = tmp_path / "seq.json"
    assert main(["check-sequences", str(without_no_op_string), str(SEQUENCES),
                 "--baseline", str(project_dictionary), "--json", str(report)]) == 1
    out = capsys.readouterr().out
    for mnemonic in ("Hbs.cmdDisp.CMD_NO_OP_STRING", "Rce.cmdDisp.CMD_NO_OP_STRING"):
        line = line_of(checkout, mnemonic)
        assert f"{checkout}:{line}: unknown command '{mnemonic}'" in out
        assert f"because command.removed {mnemonic}: opcode" in out
    # Every sequence of the library using the command is broken by the change, no other.
    using = {p.name for pattern in ("*.seq", "*.fpy") for p in SEQUENCES.glob(pattern)
             if "CMD_NO_OP_STRING" in p.read_text()}
    assert f"({len(using)} by the change, 0 already broken" in out
    rows = {r["path"].rsplit("/", 1)[-1]: r for r in json.loads(report.read_text())["sequences"]}
    assert {name for name, r in rows.items() if not r["ok"]} == using
    assert all(rows[name]["valid_before"] for name in using)
    assert {c["item"] for c in rows["checkout.seq"]["broken_by"]} == {
        "Hbs.cmdDisp.CMD_NO_OP_STRING", "Rce.cmdDisp.CMD_NO_OP_STRING"}


@pytest.mark.parametrize("line", [
    "R00:00:01 Rce.cmdDisp.CMD_NO_OPE",
    "R00:00:01 Rce.cmdDisp.CMD_TEST_CMD_1 1 2.0",
    "R00:00:01 Rce.cmdDisp.CMD_TEST_CMD_1 1 2.0 300",
    "R00:00:01 Rce.cmdDisp.CMD_TEST_CMD_1 \"one\" 2.0 3",
    "R00:00:01 Hbs.cmdDisp.CMD_NO_OP_STRING \"" + "x" * 41 + "\"",
    "R00:00:01 Rce.cmdSeq.CS_RUN \"/seq/a.bin\" SOMETIMES",
])
def test_same_rules_and_messages_as_the_dry_run(tmp_path, project_dictionary, line):
    path = tmp_path / "plan.seq"
    path.write_text(f"R00:00:00 Rce.cmdDisp.CMD_NO_OP\n; comment\n{line}\n")
    with pytest.raises(SequenceInvalid) as dry_run:
        validate(path, parse(path), project_dictionary)
    report = check_sequences(load(project_dictionary), [path])
    assert report["sequences"][0]["problems"] == str(dry_run.value).splitlines()
    assert report["sequences"][0]["problems"][0].startswith(f"{path}:3: ")


def test_syntax_error_and_unreadable_file_are_problems_not_crashes(tmp_path, project_dictionary):
    (tmp_path / "syntax.seq").write_text("R00:00:00 Rce.cmdDisp.CMD_NO_OP\nnot a record\n")
    (tmp_path / "binary.seq").write_bytes(b"\xff\xfe\x00garbage")
    report = check_sequences(load(project_dictionary), [tmp_path])
    rows = {r["path"].rsplit("/", 1)[-1]: r for r in report["sequences"]}
    assert not rows["syntax.seq"]["ok"] and ":2" in rows["syntax.seq"]["problems"][0]
    assert not rows["binary.seq"]["ok"] and "binary.seq" in rows["binary.seq"]["problems"][0]


def test_seqgen_is_the_last_check(tmp_path, project_dictionary, monkeypatch):
    """A sequence the rules accept is compiled with fprime-seqgen, as the dry run does."""
    from Ground.dictionary import sequences
    calls = []
    real = sequences.compile_all
    monkeypatch.setattr(sequences, "compile_all", lambda *a: calls.append(a) or real(*a))
    shutil.copy(SEQUENCES / "checkout.seq", tmp_path / "checkout.seq")
    assert check_sequences(load(project_dictionary), [tmp_path])["ok"]
    assert len(calls) == 1 and calls[0][1] == project_dictionary
    assert [source.name for source, _ in calls[0][0]] == ["checkout.seq"]


def test_one_seqgen_run_says_what_fprime_seqgen_says(tmp_path, project_dictionary):
    """Ground.dictionary.seqgen compiles several sequences in one process: the same binary
    as the fprime-seqgen command (the dry run's compile_sequence) writes, the same message
    when one does not compile, each sequence on its own."""
    from Ground.dictionary.seqgen import compile_all
    from Ground.dryrun import compile_sequence
    sources = {"good": (SEQUENCES / "checkout.seq").read_text(),
               "range": "R00:00:00 Rce.cmdDisp.CMD_TEST_CMD_1 1 2.0 300\n",
               "syntax": "R00:00:00 Rce.cmdDisp.CMD_NO_OP\nnot a record\n"}
    jobs = []
    for name, text in sources.items():
        (tmp_path / f"{name}.seq").write_text(text)
        jobs.append((tmp_path / f"{name}.seq", tmp_path / f"{name}.batch.bin"))
    batch = dict(zip(sources, compile_all(jobs, project_dictionary)))
    assert batch["good"] is None and batch["range"] and batch["syntax"]
    for name, (source, binary) in zip(sources, jobs):
        try:
            compile_sequence(source, project_dictionary, tmp_path / f"{name}.bin")
            alone = None
        except SequenceInvalid as error:
            alone = str(error)
        assert batch[name] == alone, name
    assert (tmp_path / "good.batch.bin").read_bytes() == (tmp_path / "good.bin").read_bytes()
    assert "out of range" in batch["range"] and "syntax error" in batch["syntax"]
    assert not (tmp_path / "range.batch.bin").exists()


@pytest.mark.parametrize("make,message", [
    (lambda tmp: tmp / "missing", "no such file or directory"),
    (lambda tmp: (tmp / "empty").mkdir() or tmp / "empty", "no sequence (.seq, .fpy) under it"),
    (lambda tmp: (tmp / "notes.txt").write_text("x") and tmp / "notes.txt", "not a sequence file"),
])
def test_bad_paths_exit_2(tmp_path, project_dictionary, capsys, make, message):
    path = make(tmp_path)
    assert main(["check-sequences", str(project_dictionary), str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and message in err


def test_missing_dictionary_exits_2(tmp_path, capsys):
    assert main(["check-sequences", str(tmp_path / "nope.json"), str(SEQUENCES)]) == 2
    assert "nope.json: file: no such file" in capsys.readouterr().err


def test_dry_run_still_refuses_what_check_sequences_refuses(tmp_path, capsys):
    """The dry run calls the shared rules (Ground/seqcheck.py) with its model cross-check."""
    from Ground.dryrun import main as dry_run
    path = tmp_path / "plan.seq"
    path.write_text(textwrap.dedent("""\
        R00:00:00 Rce.cmdDisp.CMD_NO_OP
        R00:00:01 Rce.cmdDisp.CMD_TEST_CMD_1 1 2.0 300
        """))
    assert dry_run([str(path), "--no-progress"]) == 2
    assert f"{path}:2: Rce.cmdDisp.CMD_TEST_CMD_1 argument arg3: 300 is out of range for U8" \
        in capsys.readouterr().err


def test_fpy_sequences_are_checked_by_their_compiler(tmp_path, cpp_dictionary, capsys):
    """Fpy against a dictionary that has Fpy's types (the C++ fixture's, as F Prime v4's)."""
    library = tmp_path / "library"
    library.mkdir()
    (library / "good.fpy").write_text("Ref.signalGen.SignalGen_Toggle()\nsleep(1)\n"
                                      "Ref.signalGen.SignalGen_Settings(10, 1.5, 0.0, "
                                      "Ref.SignalType.SINE)\n")
    (library / "bad.fpy").write_text("Ref.signalGen.SignalGen_Toggle()\n"
                                     "Ref.signalGen.SignalGen_Nope()\n")
    report = tmp_path / "seq.json"
    assert main(["check-sequences", str(cpp_dictionary), str(library), "--json", str(report)]) == 1
    out = capsys.readouterr().out
    assert f"{library / 'bad.fpy'}:2 Unknown name: Ref.signalGen.SignalGen_Nope()" in out
    rows = {r["path"].rsplit("/", 1)[-1]: r for r in json.loads(report.read_text())["sequences"]}
    assert rows["good.fpy"]["ok"] and not rows["bad.fpy"]["ok"]
    assert rows["good.fpy"]["commands"] == ["Ref.signalGen.SignalGen_Settings",
                                            "Ref.signalGen.SignalGen_Toggle"]


def test_fpy_broken_by_a_renamed_command(tmp_path, cpp_dictionary):
    from Ground.dictionary.test.conftest import FIXTURES, fpp_to_dict
    source = tmp_path / "model"
    shutil.copytree(FIXTURES / "CppRef", source)
    gen = source / "SignalGen.fpp"
    gen.write_text(gen.read_text().replace("SignalGen_Toggle opcode", "SignalGen_Switch opcode"))
    renamed = fpp_to_dict(source, tmp_path / "dict") / "CppRefTopologyDictionary.json"
    library = tmp_path / "library"
    library.mkdir()
    (library / "toggle.fpy").write_text("Ref.signalGen.SignalGen_Toggle()\n")
    report = check_sequences(load(renamed), [library], load(cpp_dictionary))
    (row,) = report["sequences"]
    assert not row["ok"] and row["valid_before"]
    assert [(c["kind"], c["item"]) for c in row["broken_by"]] == [
        ("command.renamed", "Ref.signalGen.SignalGen_Toggle")]
    assert "Ref.signalGen.SignalGen_Switch" in row["broken_by"][0]["detail"]
