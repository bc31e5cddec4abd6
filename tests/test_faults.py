"""The fault layer, in-process (the gateway's very code: tools/hil/), and
the node's reaction to each class of fault (docs/faults.md), judged on the
plant's truth and the node's own counters."""
import json
from pathlib import Path

import pytest

from biped_hil.bus import busload, protocol
from biped_hil.config import faults
from biped_hil.judge import gait_metrics
from conftest import ROOT, run

INPROC = ROOT / "build" / "biped-inproc"
HIL = ROOT / ".venv" / "bin" / "biped-hil"
FEEDBACK = "0x181+0x182+0x191+0x192+0x1A0"
FW_STATE_SAFE = 2
WALK = ["--mode", "walk"]


def inproc(out: Path, *args, duration=3.0):
    out.mkdir(parents=True, exist_ok=True)
    r = run([INPROC, "--out", out, "--quiet", "--duration", duration, "--bus-log", out / "bus.log", *args])
    assert r.returncode == 0, r.stderr
    read = lambda name: json.loads((out / name).read_text())   # noqa: E731
    return read("plant.json"), read("fw.json"), read("faults.json") if (out / "faults.json").exists() else None


def rule(stats, i=0):
    return stats["rules"][i]


def status_states(bus_log: Path) -> dict[int, int]:
    """FW_STATUS's st_state by the cycle the frame carries."""
    st = gait_metrics.by_cycle(bus_log, 0x300)
    return dict(zip(st.cycle.tolist(), st.signals["st_state"].astype(int).tolist()))


@pytest.fixture(scope="module")
def clean_walk(tmp_path_factory, built):
    out = tmp_path_factory.mktemp("clean")
    inproc(out, *WALK)
    return out


def test_one_percent_feedback_loss_walk_does_not_fall(tmp_path, built):
    plant, fw, st = inproc(tmp_path, *WALK, "--fault", f"{FEEDBACK}:drop=0.01", duration=10.0)
    assert not plant["fell"] and plant["model_valid"]
    assert fw["state"] == 3 and fw["faults"] == 0
    # Counted, and held: each lost frame is one missed device-cycle.
    assert 400 < rule(st)["dropped"] < 600
    assert fw["fb_missed"] == rule(st)["dropped"]


@pytest.mark.parametrize("cycles,safe", [(9, False), (10, True)])
def test_starved_for_ten_cycles_the_node_enters_safe(tmp_path, built, cycles, safe):
    start = 1000
    plant, fw, st = inproc(tmp_path, *WALK, "--fault", f"{FEEDBACK}:drop=1,from={start},to={start + cycles}",
                           duration=1.2)
    assert rule(st)["dropped"] == 5 * cycles
    states = status_states(tmp_path / "bus.log")
    assert states[start - 1] == 3
    if safe:
        # Latched in the 10th silent cycle, and it stays latched.
        assert states[start + cycles - 2] != FW_STATE_SAFE
        assert states[start + cycles - 1] == FW_STATE_SAFE and fw["state"] == FW_STATE_SAFE
        assert fw["faults"] == 0x1F
    else:
        assert FW_STATE_SAFE not in states.values() and fw["state"] == 3


def test_a_flood_never_makes_the_node_act_on_a_stale_frame(tmp_path, built, clean_walk):
    # Each cycle, before the fresh feedback, the last cycle's valid frames
    # of both drives again, and junk at the highest priority.
    plant, fw, st = inproc(tmp_path, *WALK, "--fault", "flood:n=20,kind=replay,id=0x181",
                           "--fault", "flood:n=5,kind=replay,id=0x1A0", "--fault", "flood:n=20,kind=junk,id=0x000")
    assert (tmp_path / "truth.csv").read_bytes() == (clean_walk / "truth.csv").read_bytes()
    assert fw["rx_stale"] == min(65535, rule(st, 0)["injected"] + rule(st, 1)["injected"])
    assert fw["rx_unknown"] == min(65535, rule(st, 2)["injected"]) and fw["fb_missed"] == 0


def test_duplicates_are_counted_stale_and_change_nothing(tmp_path, built, clean_walk):
    plant, fw, st = inproc(tmp_path, *WALK, "--fault", f"{FEEDBACK}:dup=0.2")
    assert (tmp_path / "truth.csv").read_bytes() == (clean_walk / "truth.csv").read_bytes()
    assert rule(st)["duplicated"] > 1000 and fw["rx_stale"] == rule(st)["duplicated"]


def test_reordering_inside_a_cycle_changes_nothing(tmp_path, built, clean_walk):
    # LEG_FB_L behind LEG_FB_R: the node takes a cycle's frames in any order.
    plant, fw, st = inproc(tmp_path, *WALK, "--fault", "0x181:reorder=1")
    assert (tmp_path / "truth.csv").read_bytes() == (clean_walk / "truth.csv").read_bytes()
    assert rule(st)["reordered"] == 2999 and fw["rx_stale"] == 0 and fw["fb_missed"] == 0


def test_a_delayed_frame_is_missed_in_its_cycle_and_stale_in_the_next(tmp_path, built):
    plant, fw, st = inproc(tmp_path, *WALK, "--fault", "0x181:delay=0.05,delay_cycles=2")
    n = rule(st)["delayed"]
    assert n > 50 and not plant["fell"]
    assert fw["fb_missed"] == n and fw["rx_stale"] == n


def test_bit_flips_are_caught_by_the_crc(tmp_path, built):
    plant, fw, st = inproc(tmp_path, *WALK, "--fault", f"{FEEDBACK}:flip=0.02")
    n = rule(st)["flipped"]
    # CRC-8 (J1850) finds every single-bit error.
    assert n > 100 and fw["rx_bad_crc"] == n and fw["fb_missed"] == n and not plant["fell"]


def test_faults_towards_the_plant_are_the_drives_to_hold(tmp_path, built):
    plant, fw, st = inproc(tmp_path, *WALK, "--fault", "0x101:drop=0.02")
    assert rule(st)["dropped"] > 20 and not plant["fell"]
    assert plant["devices"]["cmd_missing"] == rule(st)["dropped"] and st["to_plant_faulted"] == rule(st)["dropped"]
    check = busload.check_record(tmp_path / "bus.log")
    assert check.missing == rule(st)["dropped"]


def test_the_same_seed_gives_the_same_faults(tmp_path, built):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    spec = f"{FEEDBACK}:drop=0.05,dup=0.05,delay=0.02,flip=0.02"
    inproc(a, *WALK, "--fault", spec, "--fault-seed", "7", duration=2.0)
    inproc(b, *WALK, "--fault", spec, "--fault-seed", "7", duration=2.0)
    inproc(c, *WALK, "--fault", spec, "--fault-seed", "8", duration=2.0)
    assert (a / "truth.csv").read_bytes() == (b / "truth.csv").read_bytes()
    assert (a / "faults.json").read_text() == (b / "faults.json").read_text()
    assert (a / "truth.csv").read_bytes() != (c / "truth.csv").read_bytes()


def delivered(rules, seed=1, cycles=2000, frame_id=0x181):
    """Which cycles' frame `frame_id` the fault layer let through in its cycle."""
    import ctypes
    from bindings import fwapp
    out = (ctypes.c_uint8 * cycles)()
    specs = (ctypes.c_char_p * len(rules))(*[r.encode() for r in rules])
    assert fwapp.lib().shim_fault_delivered(specs, len(rules), ctypes.c_uint64(seed), cycles, frame_id, out) == 0
    return list(out)


def test_one_rule_does_not_move_another(built):
    # Another fault class in the same rule, or a rule for other IDs after
    # it, leaves the frames a rule drops where they were, frame for frame.
    alone = delivered(["0x181:drop=0.05"])
    assert 50 < alone.count(0) < 160
    assert delivered(["0x181:drop=0.05,flip=0.0,dup=0.3", "0x182:drop=0.5", "flood:n=3,kind=junk"]) == alone
    assert delivered(["0x181:drop=0.05"], seed=2) != alone


def test_the_first_active_rule_takes_a_frame(built):
    # Two windows for one ID: each rule takes the frames of its own window.
    got = delivered(["0x181:drop=1,from=100,to=200", "0x181:drop=1,from=300,to=400"], cycles=500)
    assert [k for k, ok in enumerate(got) if not ok] == list(range(100, 200)) + list(range(300, 400))


def test_sync_is_never_taken_by_an_any_id_rule(built):
    # '*' drops every frame but SYNC: the plant still steps, the feedback is gone.
    assert delivered(["*:drop=1"], cycles=50)[1:] == [0] * 49
    assert delivered(["*:drop=1"], cycles=50, frame_id=0x080) == [1] * 50
    assert delivered(["0x080:drop=1"], cycles=50, frame_id=0x080)[1:] == [0] * 49


@pytest.mark.parametrize("spec,words", [
    ("0x181:drop=2", "bad value '2' for 'drop'"),
    ("0x181:explode=1", "unknown key 'explode'"),
    ("0x900:drop=0.1", "no 11-bit CAN ID"),
    ("0x181", "is no rule"),
    ("0x181:drop=0.1,from=10,to=5", "'to' must be after 'from'"),
    ("flood:kind=junk", "needs n="),
    ("flood:n=1000", "flood n 1..200"),
    ("0x181+:drop=0.1", "ends in '+'"),
    ("0x080:dup=0.1", "SYNC (0x080) can be dropped or flipped"),
    ("0x080+0x181:reorder=0.5", "SYNC (0x080) can be dropped or flipped"),
    ("flood:n=3,kind=replay", "needs id=ID"),
])
def test_a_bad_rule_is_a_bad_argument(tmp_path, built, spec, words):
    r = run([INPROC, "--out", tmp_path, "--fault", spec])
    assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "truth.csv").exists()


def test_the_fault_file_becomes_rules(tmp_path):
    f = tmp_path / "f.toml"
    f.write_text('format = 1\n[faults]\nseed = 3\n[[faults.frames]]\nids = ["feedback", "LEG_CMD_L"]\n'
                 'drop = 0.5\nfrom_s = 1.0\nto_s = 1.01\n[[faults.flood]]\nper_cycle = 4\nkind = "replay"\n'
                 'id = "IMU_DATA"\n')
    plan = faults.load(f)
    assert plan.seed == 3
    assert plan.rules == ["0x181+0x182+0x191+0x192+0x1A0+0x101:drop=0.5,from=1000,to=1010",
                          "flood:n=4,kind=replay,id=0x1A0"]


@pytest.mark.parametrize("body,words", [
    ('[[faults.frames]]\nids = ["NOPE"]\ndrop = 0.1\n', "'NOPE' is no frame"),
    ('[[faults.frames]]\nids = ["feedback"]\ndrop = 1.5\n', "'drop' needs a number 0..1"),
    ('[[faults.frames]]\nids = ["feedback"]\n', "a rule with no fault"),
    ('[[faults.frames]]\ndrop = 0.1\n', "'ids' is required"),
    ('[[faults.flood]]\nper_cycle = 3\nkind = "replay"\n', "needs 'id'"),
    ('[[faults.flood]]\nper_cycle = 0\n', "'per_cycle' needs an integer 1..200"),
    ('color = 3\n', "unknown key 'color'"),
    ('', "no rule"),
    ('[[faults.frames]]\nids = ["feedback"]\ndrop = 0.1\nfrom_s = 1.0\nto_s = 1.0004\n', "at least one cycle"),
    ('[[faults.frames]]\nids = ["feedback"]\nfrom_s = 1.0\n', "a rule with no fault"),
    ('[[faults.frames]]\nids = ["SYNC"]\ndelay = 0.1\n', "SYNC can be dropped or flipped"),
    # The sensors' own faults (tests/test_sensor_faults.py).
    ("[faults.sensors]\nnoise_color = 1\n", "unknown key 'noise_color'"),
    ("[faults.sensors]\nsensor_delay_cycles = 51\n", "'sensor_delay_cycles' needs an integer 0..50"),
    ("[faults.sensors]\nsensor_delay_cycles = 0.5\n", "'sensor_delay_cycles' needs an integer"),
    ("[faults.sensors]\nnoise_enc_rad = -1\n", "'noise_enc_rad' needs a number 0..1"),
    ("sensors = 3\n", "[faults.sensors] must be a table"),
])
def test_a_bad_fault_file_names_its_key(tmp_path, built, body, words):
    f = tmp_path / "bad.toml"
    f.write_text("format = 1\n[faults]\n" + body)
    with pytest.raises(faults.FaultError) as e:
        faults.load(f)
    assert words in str(e.value) and str(f) in str(e.value)


def test_run_with_a_fault_file(tmp_path, built):
    out = tmp_path / "run"
    r = run([HIL, "run", "--scenario", "walk", "--transport", "inprocess", "--duration", "2", "--quiet",
             "--out", out, "--faults", ROOT / "scenarios" / "faults" / "loss1.toml"])
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["faults"]["rules"][0]["dropped"] > 0 and s["controller"]["fb_missed"] == s["faults"]["rules"][0]["dropped"]
    assert s["bus_frames_missing"] == 0


def test_seventeen_rules_are_a_bad_argument_before_any_file(tmp_path, built):
    rules = [a for _ in range(17) for a in ("--fault", "0x181:drop=0.1")]
    r = run([INPROC, "--out", tmp_path / "o", *rules])
    assert r.returncode == 2 and "at most 16" in r.stderr and not (tmp_path / "o").exists()


def test_a_starved_node_ends_the_run_as_biped_fw_does(tmp_path, built):
    # 20 cycles without any feedback: SAFE after 10, the run over after 20
    # (exit 5), the files written whole.
    out = tmp_path / "o"
    out.mkdir()
    r = run([INPROC, "--out", out, "--quiet", "--duration", "3", "--mode", "walk",
             "--fault", f"{FEEDBACK}:drop=1,from=1000,to=1030"])
    assert r.returncode == 5 and "every device silent for 20 cycles (cycle 1019)" in r.stderr
    plant = json.loads((out / "plant.json").read_text())
    assert plant["cycles"] == 1020 and (out / "truth.csv").read_text().endswith("\n")


def test_run_refuses_a_missing_fault_file(tmp_path, built):
    r = run([HIL, "run", "--scenario", "walk", "--transport", "inprocess", "--out", tmp_path / "o",
             "--faults", tmp_path / "none.toml"])
    assert r.returncode == 2 and "no fault file" in r.stderr and "Traceback" not in r.stderr
