"""`biped-hil run`'s options drawn over their ranges and past them
(hypothesis): never a traceback; exit 0 or 1 with the session's summary,
or exit 2 with one line that says what is wrong."""
import math

from hypothesis import HealthCheck, event, given, settings, strategies as st

from conftest import ROOT, run

HIL = ROOT / ".venv" / "bin" / "biped-hil"


def number(lo, hi):
    """Inside [lo, hi] mostly, and now and then past either end or not a number."""
    inside = st.floats(lo, hi, allow_nan=False)
    past = st.sampled_from([lo - 1.0, hi + 1.0, hi * 10 + 1e6, -math.inf, math.inf, math.nan])
    return st.one_of(inside, inside, inside, past)


def text_of(x) -> str:
    return repr(x) if isinstance(x, float) else str(x)


OPTIONS = {
    # Short sessions: the property is about the options, not the walk.
    "--duration": number(0.001, 0.25),
    "--push": number(-1000.0, 1000.0),
    "--push-start": number(0.0, 0.3),
    "--push-duration": number(0.0, 0.3),
    "--steps": st.one_of(st.integers(-2, 1002), st.sampled_from(["x", "1.5"])),
    "--comp": st.sampled_from(["on", "off", "maybe"]),
    "--mode": st.sampled_from(["stand", "walk", "run"]),
    "--balance": st.sampled_from(["paper", "dcm", "zmp"]),
    "--stepping": st.sampled_from(["on", "off", "1"]),
    "--modulation": st.sampled_from(["on", "off", ""]),
    "--foot": st.sampled_from(["centred", "paper", "flat"]),
    "--set": st.sampled_from(["zmp_comp.k_gain=3", "zmp_comp.k_gain=1e9", "no.such=1", "zmp_comp.k_gain"]),
    "--param": st.sampled_from(["friction_mu=0.8", "friction_mu=-1", "nope=1"]),
}
option_sets = st.dictionaries(st.sampled_from(sorted(OPTIONS)), st.none(), max_size=5).flatmap(
    lambda keys: st.fixed_dictionaries({k: OPTIONS[k] for k in keys}))


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(option_sets, st.sampled_from(["stand", "walk", "push15"]))
def test_run_never_tracebacks_and_exits_with_a_meaning(tmp_path_factory, built, options, scenario):
    out = tmp_path_factory.mktemp("run")
    args = [a for k, v in options.items() for a in (k, text_of(v))]
    r = run([HIL, "run", "--scenario", scenario, "--out", out / "o", "--transport", "inprocess", "--quiet", *args])
    event(f"exit {r.returncode}")
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode in (0, 1, 2), (args, r.returncode, r.stderr)
    if r.returncode == 2:
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("biped-hil"), (args, r.stderr)
    else:
        assert r.stdout.startswith(f"{scenario} [inprocess]: ") and r.stderr == "", (args, r.stderr)
