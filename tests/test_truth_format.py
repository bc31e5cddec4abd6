"""truth.csv's number format (sim/plant/number_format.hpp) is printf's
"%.9g" to the byte: against Python's "%.9g" (correctly rounded, ties to
even, like glibc's printf) over random doubles, values across the fast
path's edges (1e-6, 1e9, the powers of ten between), and exact ties at
the ninth digit."""
import random
import struct
import subprocess

from conftest import ROOT

CHECK = ROOT / "build" / "format-check"


def _values(n: int, seed: int = 3) -> list[float]:
    rnd = random.Random(seed)
    out = []
    for i in range(n):
        kind = i % 5
        if kind == 0:
            v = struct.unpack("<d", rnd.getrandbits(64).to_bytes(8, "little"))[0]
        elif kind == 1:
            v = rnd.uniform(-1, 1) * 10.0 ** rnd.uniform(-9, 11)
        elif kind == 2:   # an exact tie at the ninth digit, where one exists in binary
            v = (rnd.randrange(10 ** 8, 10 ** 9) * 10 + 5) * 2.0 ** rnd.randrange(-40, 0)
        elif kind == 3:   # just around a power of ten
            p = 10.0 ** rnd.randrange(-8, 11)
            v = p * (1 + rnd.choice((-2, -1, 0, 1, 2)) * 2.0 ** -52)
        else:             # the sort of figure truth.csv carries
            v = round(rnd.gauss(0, 1), rnd.randrange(0, 12)) * rnd.choice((1e-3, 1, 1e2))
        if v == v and abs(v) != float("inf"):
            out.append(v + 0.0)
    return out


def test_the_format_is_printf_g9(built):
    values = _values(200_000)
    text = "".join(f"{struct.unpack('<Q', struct.pack('<d', v))[0]:016x}\n" for v in values)
    r = subprocess.run([str(CHECK)], input=text, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    got = r.stdout.splitlines()
    assert len(got) == len(values)
    wrong = [(v, g, "%.9g" % v) for v, g in zip(values, got) if g != "%.9g" % v]
    assert wrong == []


def test_bad_input_is_refused(built):
    r = subprocess.run([str(CHECK)], input="zz\n", capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "not a hex double" in r.stderr
