"""Authenticated FW_CMD (docs/protocol.md, "Authenticated commands"): the
node's AES-128-CMAC against RFC 4493 and against Python's `cryptography`,
the node's rejections through the bindings, each counted, and the key
file's rules on both sides."""
import os
import random

import pytest

from biped_hil.bus import busload, protocol, secoc
from conftest import ROOT, run
from bindings import fwapp

FW_CMD = 0x600
FW_BIN = ROOT / "build" / "biped-fw"
HIL = ROOT / ".venv" / "bin" / "biped-hil"

# RFC 4493, section 4: the key, the message, and the tags of its first 0, 16, 40 and 64 bytes.
RFC_KEY = bytes.fromhex("2b7e151628aed2a6abf7158809cf4f3c")
RFC_MSG = bytes.fromhex("6bc1bee22e409f96e93d7e117393172aae2d8a571e03ac9c9eb76fac45af8e51"
                        "30c81c46a35ce411e5fbc1191a0a52eff69f2445df4f9b17ad2b417be66c3710")
RFC_TAGS = {0: "bb1d6929e95937287fa37d129b756746", 16: "070a16b46b4d4144f79bdd9dd04a287c",
            40: "dfa66747de9ae63030ca32611497c827", 64: "51f0bebf7e3b9d92fc49741779363cfe"}


@pytest.mark.parametrize("length", sorted(RFC_TAGS))
def test_cmac_matches_rfc_4493(built, length):
    assert fwapp.node_cmac(RFC_KEY, RFC_MSG[:length]).hex() == RFC_TAGS[length]
    assert secoc.cmac(RFC_KEY, RFC_MSG[:length]).hex() == RFC_TAGS[length]


def test_the_harness_and_the_node_agree_on_the_frame(built):
    import ctypes
    layout = (ctypes.c_uint * 3)()
    fwapp.lib().shim_fw_cmd_layout(layout)
    assert list(layout) == [secoc.MAC_OFFSET, secoc.MAC_LEN, secoc.AUTH_END - secoc.AUTH_FIRST]


def test_cmac_agrees_with_cryptography(built):
    rng = random.Random(4493)
    for _ in range(2000):
        key = rng.randbytes(16)
        msg = rng.randbytes(rng.randrange(0, 81))
        assert fwapp.node_cmac(key, msg) == secoc.cmac(key, msg), (key.hex(), msg.hex())


def stepped(app, cycles):
    for _ in range(cycles):
        app.step()
    app.begin()
    return app


def sealed(data: bytes) -> bytes:
    return protocol.seal(FW_CMD, data)


@pytest.fixture
def app(built):
    return stepped(fwapp.App(), 1)


def test_an_authentic_command_is_taken(app):
    app.command(fc_command=3)
    assert app.counters["cmd_accepted"] == 1 and app.end()[0x300]["st_state"] == 2


def test_a_forged_command_is_rejected_and_counted(app):
    app.rx(*secoc.sign(bytes(16), {"fc_counter": 1, "fc_command": 3}, app.cycle))     # another key
    _, good = app.sender.command(app.cycle, fc_command=3)
    flipped = bytearray(good)
    flipped[2] ^= 0x01                  # the command changed after signing, CRC made good again
    app.rx(FW_CMD, sealed(bytes(flipped)))
    flipped = bytearray(good)
    flipped[12] ^= 0x80                 # the MAC itself
    app.rx(FW_CMD, sealed(bytes(flipped)))
    c = app.counters
    assert c["cmd_forged"] == 3 and c["cmd_accepted"] == 0 and app.end()[0x300]["st_state"] != 2


def test_a_replayed_command_is_rejected_and_counted(app):
    cmd = app.sender.command(app.cycle, fc_command=0)
    app.rx(*cmd)
    app.rx(*cmd)
    app.rx(*secoc.sign(fwapp.TEST_KEY, {"fc_counter": 9, "fc_command": 3}, app.sender.freshness - 1))
    c = app.counters
    assert c["cmd_accepted"] == 1 and c["cmd_replayed"] == 2 and app.end()[0x300]["st_state"] != 2


def test_a_stale_command_is_rejected_and_counted(built):
    app = stepped(fwapp.App(), 1200)
    # Authentic and later than any accepted, but stamped outside the window:
    # kept back 1001 cycles, or from 101 cycles ahead (a recording of a
    # session before the node restarted).
    app.rx(*secoc.sign(fwapp.TEST_KEY, {"fc_counter": 1, "fc_command": 3}, app.cycle - 1001))
    app.rx(*secoc.sign(fwapp.TEST_KEY, {"fc_counter": 2, "fc_command": 3}, app.cycle + 101))
    app.rx(*secoc.sign(fwapp.TEST_KEY, {"fc_counter": 3, "fc_command": 0}, app.cycle - 1000))   # just inside
    c = app.counters
    assert c["cmd_stale"] == 2 and c["cmd_accepted"] == 1


def test_a_command_cut_short_of_its_mac_is_rejected_and_counted(app):
    _, good = app.sender.command(app.cycle, fc_command=3)
    app.rx(FW_CMD, good[:12])
    app.rx(FW_CMD, good[:8])            # the unauthenticated frame of old
    app.rx(FW_CMD, good + bytes(4))     # too long: a length error, not an attack on the MAC
    c = app.counters
    assert c["cmd_mac_short"] == 2 and c["rx_bad_len"] == 1 and c["cmd_accepted"] == 0


def test_a_corrupted_command_is_a_fault_not_a_forgery(app):
    _, good = app.sender.command(app.cycle, fc_command=3)
    bad = bytearray(good)
    bad[3] ^= 0x10                      # CRC left as it was
    app.rx(FW_CMD, bytes(bad))
    assert app.counters["rx_bad_crc"] == 1 and app.counters["cmd_forged"] == 0


def test_without_a_key_no_command_is_taken(built):
    app = stepped(fwapp.App(key=None), 1)
    app.rx(*secoc.sign(fwapp.TEST_KEY, {"fc_counter": 1, "fc_command": 3}, app.cycle))
    assert app.counters["cmd_forged"] == 1 and app.counters["cmd_accepted"] == 0


def test_the_status_reports_the_rejections(app):
    cmd = app.sender.command(app.cycle, fc_command=0)
    app.rx(*cmd)
    app.rx(*cmd)
    app.rx(*secoc.sign(bytes(16), {"fc_counter": 5}, app.cycle))
    seen = {}
    for _ in range(12):
        st = app.end()[0x300]
        seen.update({k: v for k, v in st.items() if k.startswith("dg_cmd")})
        app.begin()
        app.feedback()
    assert seen["dg_cmd_replayed"] == 1 and seen["dg_cmd_forged"] == 1 and seen["dg_cmd_accepted"] == 1
    assert seen["dg_cmd_stale"] == 0 and seen["dg_cmd_mac_short"] == 0


def test_fw_cmd_keeps_the_bus_in_budget():
    assert busload.worst_cycle_pct(busload.BusConfig.from_dbc()) <= busload.BUDGET_PCT
    assert protocol.database().get_message_by_name("FW_CMD").length == 16


def key_file(tmp_path, mode=0o600, text=None):
    path = tmp_path / "key"
    path.write_text(text if text is not None else fwapp.TEST_KEY.hex() + "\n")
    os.chmod(path, mode)
    return path


@pytest.mark.parametrize("mode,text,words", [
    (0o644, None, "mode 0644 refused"),
    (0o640, None, "mode 0640 refused"),
    (0o600, "zz" * 16, "not a key"),
    (0o600, "ab" * 15, "not a key"),
    (0o600, "ab" * 17, "not a key"),
])
def test_biped_fw_refuses_a_bad_key_file(tmp_path, built, mode, text, words):
    path = key_file(tmp_path, mode, text)
    r = run([FW_BIN, "--key", path, "--duration", "0.01"])
    assert r.returncode == 2 and words in r.stderr
    assert fwapp.TEST_KEY.hex() not in r.stderr + r.stdout
    with pytest.raises(secoc.KeyFileError, match=words.split()[0]):
        secoc.load_key(path)


def test_biped_fw_refuses_a_missing_key_file(tmp_path, built):
    r = run([FW_BIN, "--key", tmp_path / "none", "--duration", "0.01"])
    assert r.returncode == 2 and "cannot open it" in r.stderr and "keygen" in r.stderr


def test_biped_fw_takes_a_good_key_file(tmp_path, built):
    # Past the key, the next thing it needs is the bus.
    r = run([FW_BIN, "--key", key_file(tmp_path), "--duration", "0.01", "--iface", "nosuchcan0"])
    assert r.returncode == 3 and "key" not in r.stderr.lower()


def test_keygen_writes_a_fresh_0600_key_and_never_overwrites(tmp_path, built):
    path = tmp_path / "k"
    r = run([HIL, "keygen", path])
    assert r.returncode == 0, r.stderr
    assert oct(path.stat().st_mode & 0o777) == "0o600" and len(secoc.load_key(path)) == 16
    assert path.read_text().strip() not in r.stdout + r.stderr
    again = run([HIL, "keygen", path])
    assert again.returncode == 2 and "exists" in again.stderr
