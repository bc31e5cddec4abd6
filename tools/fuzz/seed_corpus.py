"""The receive-path fuzzer's seed corpus from a recorded session (bus.log,
candump -L): the frames the plant and the harness sent the node, in the
harness's input format (tools/fuzz/fuzz_rx.c), a few cycles per seed.

    python tools/fuzz/seed_corpus.py BUS_LOG OUT_DIR [--walk]
"""
import sys
from pathlib import Path

from biped_hil.bus import protocol
from biped_hil.bus import candump
from biped_hil.mcu.m4 import NODE_IDS, SYNC_ID

CYCLES_PER_SEED = 4
MAX_SEEDS = 400


def main(argv) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    log, out = Path(argv[0]), Path(argv[1])
    walk = "--walk" in argv[2:]
    if not log.exists():
        print(f"seed_corpus: {log} is missing", file=sys.stderr)
        return 3
    out.mkdir(parents=True, exist_ok=True)
    seed, cycles, n = bytearray([1 if walk else 0]), 0, 0
    new_cycle = False
    for can_id, data in candump.read(log).frames():
        if can_id == SYNC_ID:                 # the node's next cycle
            new_cycle = True
            cycles += 1
            if cycles > CYCLES_PER_SEED:
                (out / f"seed{n:04d}").write_bytes(bytes(seed))
                n += 1
                if n >= MAX_SEEDS:
                    break
                seed, cycles = bytearray([1 if walk else 0]), 0
            continue
        if can_id in NODE_IDS:
            continue
        seed += bytes((1 if new_cycle else 0, can_id & 0xFF, can_id >> 8, len(data))) + data
        new_cycle = False
    # Commands the harness signs (ctl bits 1 and 2: CRC and MAC), each
    # command and compensator switch once, for the handling behind the
    # authentication.
    cmd = bytearray([1 if walk else 0])
    for command in range(6):
        for comp_mode in range(3):
            can_id, data = protocol.encode("FW_CMD", {"fc_counter": 3 * command + comp_mode, "fc_command": command,
                                                      "fc_comp_mode": comp_mode, "fc_params_valid": comp_mode == 2,
                                                      "fc_k_gain": 2.5, "fc_boundary": 0.04})
            cmd += bytes((1 | 2 | 4, can_id & 0xFF, can_id >> 8, len(data))) + data
    (out / "commands").write_bytes(bytes(cmd))
    print(f"seed_corpus: {n + 1} seeds in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
