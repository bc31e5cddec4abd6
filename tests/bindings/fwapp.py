"""ctypes bindings of the controller's node logic and core (build/libfwapp.so):
fw_app driven from pytest with frames encoded by cantools, as on the bus."""
import ctypes

from biped_hil.bus import protocol, secoc

from . import check_abi
from . import lib as _any_lib

COUNTERS = ("rx_unknown", "rx_bad_len", "rx_bad_crc", "rx_out_of_range", "rx_stale", "fb_missed",
            "cmd_accepted", "cmd_forged", "cmd_replayed", "cmd_stale", "cmd_mac_short")
# The bindings' FW_CMD key: a test's own, never a deployment's.
TEST_KEY = bytes(range(0x10, 0x20))
FEEDBACK = ("LEG_FB_L", "LEG_FB_R", "FOOT_FT_L", "FOOT_FT_R", "IMU_DATA")
COUNTER_SIGNAL = {"LEG_FB_L": "fb_l_counter", "LEG_FB_R": "fb_r_counter", "FOOT_FT_L": "ft_l_counter",
                  "FOOT_FT_R": "ft_r_counter", "IMU_DATA": "imu_counter"}


TX_FRAMES, FRAME_LEN, KEY_LEN, JOINTS = 4, 64, 16, 6


def lib():
    L = check_abi(_any_lib(), "shim", {"counters": len(COUNTERS), "tx_frames": TX_FRAMES, "frame_len": FRAME_LEN,
                                        "key": KEY_LEN, "joints": JOINTS, "fw_cmd_layout": 3})
    L.shim_app_size.restype = ctypes.c_size_t
    L.shim_watchdog_cycles.restype = ctypes.c_uint32
    L.shim_faults.restype = ctypes.c_uint
    return L


class App:
    def __init__(self, autostart=True, options=None, key=TEST_KEY):
        """options: the ports' controller options, e.g. {"--mode": "walk"};
        key: FW_CMD's key, provisioned as --key does (None: none)."""
        self.buf = ctypes.create_string_buffer(lib().shim_app_size())
        if options:
            names = (ctypes.c_char_p * len(options))(*[k.encode() for k in options])
            values = (ctypes.c_char_p * len(options))(*[str(v).encode() for v in options.values()])
            if lib().shim_init_args(self.buf, int(autostart), len(options), names, values) != 0:
                raise ValueError(f"bad controller options {options}")
        else:
            lib().shim_init(self.buf, int(autostart))
        if key is not None:
            lib().shim_set_key(self.buf, (ctypes.c_uint8 * KEY_LEN)(*key))
        self.sender = secoc.Sender(key or bytes(16))
        self.cycle = 0

    def command(self, **values):
        """An authenticated FW_CMD (fc_command=..., ...), stamped with this cycle."""
        self.rx(*self.sender.command(self.cycle, **values))

    def begin(self) -> dict:
        cid = ctypes.c_uint32()
        data = (ctypes.c_uint8 * 64)()
        n = lib().shim_begin(self.buf, ctypes.byref(cid), data)
        return protocol.decode(cid.value, bytes(data[:n]))

    def rx(self, can_id: int, data: bytes):
        lib().shim_rx(self.buf, can_id, len(data), (ctypes.c_uint8 * max(len(data), 1))(*data))

    def end_raw(self) -> dict:
        """The cycle's frames as sent: {CAN ID: payload bytes}."""
        ids = (ctypes.c_uint32 * TX_FRAMES)()
        lens = (ctypes.c_uint8 * TX_FRAMES)()
        data = (ctypes.c_uint8 * (TX_FRAMES * FRAME_LEN))()
        n = lib().shim_end(self.buf, ids, lens, data)
        self.cycle += 1
        return {ids[i]: bytes(data[FRAME_LEN * i:FRAME_LEN * i + lens[i]]) for i in range(n)}

    def end(self) -> dict:
        return {cid: protocol.decode(cid, payload) for cid, payload in self.end_raw().items()}

    def feedback(self, cycle=None, skip=(), **values):
        """Every device's frame for a cycle (default: the current one)."""
        counter = (self.cycle if cycle is None else cycle) & 0xFF
        for name in FEEDBACK:
            if name in skip:
                continue
            v = {COUNTER_SIGNAL[name]: counter}
            v.update({k: val for k, val in values.items()
                      if k in {s.name for s in protocol.database().get_message_by_name(name).signals}})
            self.rx(*protocol.encode(name, v))

    def step(self, **values) -> dict:
        self.begin()
        self.feedback(**values)
        return self.end()

    @property
    def complete(self) -> bool:
        return bool(lib().shim_complete(self.buf))

    @property
    def state(self) -> int:
        return lib().shim_state(self.buf)

    @property
    def faults(self) -> int:
        return lib().shim_faults(self.buf)

    @property
    def counters(self) -> dict:
        out = (ctypes.c_uint16 * len(COUNTERS))()
        lib().shim_counters(self.buf, out)
        return dict(zip(COUNTERS, out))


def stand_torques(q, qd, pitch=0.0, pitch_rate=0.0):
    f6 = ctypes.c_float * JOINTS
    tau = f6()
    lib().shim_stand(f6(*q), f6(*qd), ctypes.c_float(pitch), ctypes.c_float(pitch_rate), tau)
    return list(tau)


def watchdog_cycles() -> int:
    return lib().shim_watchdog_cycles()


def node_cmac(key: bytes, msg: bytes) -> bytes:
    """The node's AES-128-CMAC (protocol/cmac.c) of msg."""
    tag = (ctypes.c_uint8 * KEY_LEN)()
    lib().shim_cmac((ctypes.c_uint8 * KEY_LEN)(*key), (ctypes.c_uint8 * max(len(msg), 1))(*msg), len(msg), tag)
    return bytes(tag)
