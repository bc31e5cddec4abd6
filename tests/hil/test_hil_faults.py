"""Faults on the live bus: the node on vcan0, the plant on vcan1, the C
gateway between them (tools/hil/can_gateway.c). Its faults are the
in-process runner's, frame for frame, so the two sessions agree to the
byte, and the reactions are those the in-process tests establish. A plan
of the sensors' faults alone needs no gateway: the plant plays them."""
import pytest

from biped_hil.config import faults, scenario
from biped_hil.bus import protocol
from biped_hil.run import session
from conftest import ROOT

pytestmark = pytest.mark.hil


@pytest.fixture(scope="module")
def sessions(hil_iface, tmp_path_factory):
    base = tmp_path_factory.mktemp("faults")
    plan = faults.load(ROOT / "scenarios" / "faults" / "mixed.toml")
    out = {}
    for transport in ("socketcan", "inprocess"):
        req = session.Request(scenario=scenario.load("walk"), out=base / transport, transport=transport,
                              duration_s=1.5, quiet=True, faults=plan)
        out[transport] = (req.out, session.run(req))
    return out


def test_the_gateway_gives_the_in_process_faults(sessions):
    (s_dir, s_sum), (i_dir, i_sum) = sessions["socketcan"], sessions["inprocess"]
    assert s_sum["faults"] == i_sum["faults"]
    counts = s_sum["faults"]["rules"]
    assert all(counts[0][k] > 0 for k in ("delayed", "reordered"))
    assert all(counts[1][k] > 0 for k in ("dropped", "duplicated", "flipped"))
    assert counts[2]["dropped"] > 0 and counts[3]["injected"] > 0 and counts[4]["injected"] > 0
    assert (s_dir / "truth.csv").read_bytes() == (i_dir / "truth.csv").read_bytes()
    assert (s_dir / "bus.log").read_bytes() == (i_dir / "bus.log").read_bytes()


def test_the_node_counts_every_fault_and_walks_on(sessions):
    s_dir, s = sessions["socketcan"]
    c, rules = s["controller"], s["faults"]["rules"]
    assert not s["fell"] and s["model_valid"] and c["state"] == 3
    assert c["rx_bad_crc"] == rules[1]["flipped"]
    assert c["rx_unknown"] == rules[4]["injected"]
    # Stale: the replayed frames, the duplicates, the delayed frames, and
    # over SocketCAN the devices' second answers to a boot SYNC(0) the node
    # repeated before the first came (a busy machine), one per device.
    boot_repeats = len(protocol.database().get_message_by_name("SYNC").receivers) * s["devices"]["sync_repeats"]
    assert c["rx_stale"] == (rules[3]["injected"] + rules[1]["duplicated"] + rules[0]["delayed"] + boot_repeats)
    # The drives held through each lost command; the record lacks just those.
    assert s["devices"]["cmd_missing"] == rules[2]["dropped"]
    assert s["bus_frames_missing"] == rules[2]["dropped"]


def test_noisy_late_sensors_under_a_push_are_the_in_process_run_to_the_byte(hil_iface, tmp_path):
    # The push sweep's fault plan on its recovery mode, pushed hard at an
    # onset between the 8-point grid's: the plant plays the sensors alike
    # behind either bus.
    plan = faults.load(ROOT / "scenarios" / "faults" / "noisy_delayed.toml")
    sc = scenario.load("walk")
    sc.override_controller(balance="dcm", stepping=True)
    got = {}
    for transport in ("socketcan", "inprocess"):
        req = session.Request(scenario=sc, out=tmp_path / transport, transport=transport, duration_s=2.6,
                              push_n=30.0, push_start_s=2.05, comp=True, quiet=True, faults=plan)
        got[transport] = (req.out, session.run(req))
    (s_dir, s_sum), (i_dir, i_sum) = got["socketcan"], got["inprocess"]
    assert s_sum["sensors"] == plan.sensors and s_sum["faults"] is None
    assert s_sum["controller"]["fb_missed"] == 0 and s_sum["bus_frames_missing"] == 0
    assert (s_dir / "truth.csv").read_bytes() == (i_dir / "truth.csv").read_bytes()
    assert (s_dir / "bus.log").read_bytes() == (i_dir / "bus.log").read_bytes()
