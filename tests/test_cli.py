"""Bad arguments, missing files and a host without CAN: each binary gives a
clear one-line error and an exit code that means something."""
import json

import pytest

from biped_hil.run import vm

from conftest import ROOT, run

HIL = ROOT / ".venv" / "bin" / "biped-hil"


@pytest.mark.parametrize("binary", ["biped-fw", "biped-sim", "biped-inproc"])
def test_help(built, binary):
    r = run([built.BUILD / binary, "--help"])
    assert r.returncode == 0 and r.stdout.startswith("usage:") and "exit codes" in r.stdout


def test_hil_help():
    r = run([HIL, "--help"])
    assert r.returncode == 0 and "run" in r.stdout
    r = run([HIL, "run", "--help"])
    assert r.returncode == 0 and "--transport" in r.stdout


@pytest.mark.parametrize("binary,args,needle", [
    ("biped-fw", ["--bogus"], "unknown option '--bogus'"),
    ("biped-fw", ["--duration", "-1"], "--duration needs seconds 0.001..16000, got '-1'"),
    ("biped-fw", ["--duration", "abc"], "--duration needs seconds 0.001..16000, got 'abc'"),
    ("biped-fw", ["--fb-timeout-ms", "0"], "--fb-timeout-ms needs an integer 1..60000"),
    ("biped-fw", ["--cycles", "2.5"], "--cycles needs an integer 1..16000000, got '2.5'"),
    ("biped-fw", ["extra"], "unexpected argument 'extra'"),
    ("biped-sim", ["--out"], "--out needs a value"),
    ("biped-sim", ["--duration", "5"], "--out DIR is required"),
    ("biped-sim", ["--out", "/tmp", "--push", "x"], "--push needs a number, got 'x'"),
    ("biped-sim", ["--out", "/tmp", "--substeps", "2.5"], "--substeps needs an integer"),
    ("biped-inproc", ["--out", "/tmp", "--duration", "0"], "--duration needs a value in 0.001..100000 s, got 0"),
    ("biped-inproc", ["--frobnicate"], "unknown or incomplete option '--frobnicate'"),
])
def test_bad_arguments(built, binary, args, needle):
    r = run([built.BUILD / binary, *args])
    assert r.returncode == 2
    assert needle in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_inproc_unwritable_out(built, tmp_path):
    r = run([built.INPROC_BIN, "--out", tmp_path / "does" / "not" / "exist", "--duration", "0.01"])
    assert r.returncode == 1 and "cannot write" in r.stderr


def test_missing_can_names_the_fix(built):
    """Without SocketCAN in the kernel the binaries name the VM runner; with it,
    a missing interface names 'make vcan'. Exit code 3 either way."""
    for binary, extra in (("biped-fw", []), ("biped-sim", ["--out", "/tmp"])):
        r = run([built.BUILD / binary, "--iface", "vcan-missing", *extra])
        assert r.returncode == 3
        assert len(r.stderr.strip().splitlines()) == 1
        if vm.kernel_has_can():
            assert "'vcan-missing' does not exist" in r.stderr and "make vcan" in r.stderr
        else:
            assert "no SocketCAN" in r.stderr and "biped-hil run --transport socketcan" in r.stderr


@pytest.mark.parametrize("args,needle", [
    (["run", "--scenario", "nope", "--out", "x"], "no scenario 'nope'"),
    (["run", "--scenario", "stand", "--out", "x", "--transport", "can9"], "invalid choice"),
    (["run", "--scenario", "stand", "--out", "x", "--comp", "maybe"], "must be 'on' or 'off'"),
    (["run", "--scenario", "stand", "--out", "x", "--duration", "-3", "--transport", "inprocess"],
     "--duration needs 0.001..100000 s, got -3"),
    (["frobnicate"], "invalid choice"),
])
def test_hil_bad_arguments(args, needle):
    r = run([HIL, *args])
    assert r.returncode == 2
    assert needle in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("text,needle", [
    ("format = 1\n[session]\nduraton_s = 3\n", "unknown key 'session.duraton_s'"),
    ("format = 1\n[sesion]\nduration_s = 3\n", "unknown section '[sesion]'"),
    ("format = 1\n[push]\nforce_n = 'strong'\n", "'push.force_n' must be float"),
    ("format = 1\n[push]\nforce_n = 5000\n", "'push.force_n' = 5000.0 is outside"),
    ("[session]\nduration_s = 3\n", "'format = 1' is required"),
    ("format = 1\n[session\n", "not valid TOML"),
])
def test_bad_scenario_files_name_key_and_file(tmp_path, text, needle):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    r = run([HIL, "run", "--scenario", path, "--out", tmp_path / "o", "--transport", "inprocess"])
    assert r.returncode == 2
    assert needle in r.stderr and str(path) in r.stderr


def test_run_into_a_file_is_one_line_and_exit_2(tmp_path, built):
    target = tmp_path / "not_a_dir"
    target.write_text("x")
    r = run([HIL, "run", "--scenario", "stand", "--out", target, "--transport", "inprocess", "--duration", "0.1"])
    assert r.returncode == 2 and "is a file, not a directory" in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert target.read_text() == "x"


@pytest.mark.parametrize("extra,needle", [
    (["--push", "1e9"], "--push needs -1000..1000 N, got 1e+09"),
    (["--push", "nan"], "--push needs -1000..1000 N, got nan"),
    (["--push-start", "-1", "--push", "10"], "--push-start needs 0..100000 s, got -1"),
    (["--duration", "0.0004"], "--duration needs 0.001..100000 s, got 0.0004"),
    (["--push", "10", "--push-duration", "0"], "the push of 10 N lasts 0 s"),
    (["--push", "10", "--push-start", "100", "--duration", "3"], "the push starts at 100 s, at or after"),
    (["--push-start", "100", "--duration", "3"], "there is no force: add --push N"),
    (["--push-duration", "0"], "there is no force: add --push N"),
])
def test_run_options_are_held_to_the_programs_ranges_before_anything_starts(tmp_path, built, extra, needle):
    """The ranges are the plant's own (biped-sim --list-options); a push
    that cannot act is refused, not run without it."""
    r = run([HIL, "run", "--scenario", "stand", "--out", tmp_path / "o", "--transport", "inprocess", "--quiet",
             *extra])
    assert r.returncode == 2 and needle in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_the_plant_publishes_its_options_and_holds_to_them(built):
    rows = {o["name"]: o for o in json.loads(run([built.SIM_BIN, "--list-options"]).stdout)}
    assert rows["--push"]["min"] == -1000 and rows["--duration"]["min"] == 0.001 and rows["--substeps"]["integer"]
    for binary in (built.SIM_BIN, built.INPROC_BIN):
        assert json.loads(run([binary, "--list-options"]).stdout) == list(rows.values())
        r = run([binary, "--out", "/tmp", "--push-duration", "1e6"])
        assert r.returncode == 2 and "--push-duration needs a value in 0..100000 s, got 1000000" in r.stderr




def test_quiet_shows_no_program_lines_and_keeps_the_reason(capsys):
    """--quiet: neither progress nor the programs' own lines reach stderr;
    the last line stays the reason a failed session reports."""
    from biped_hil.run import session
    lines = ["t=0.5 s", "biped-inproc: every device silent", "t=1.0 s"]
    assert session._progress("[inprocess]", 1.0, iter(lines), quiet=True) == "biped-inproc: every device silent"
    assert capsys.readouterr().err == ""
    session._progress("[inprocess]", 1.0, iter(lines), quiet=False)
    assert "every device silent" in capsys.readouterr().err
