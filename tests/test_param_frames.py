"""PARAM_GET / PARAM_SET / PARAM_VALUE through the node logic (fw_app, by its
bindings), with the encoded frames the bus carries (docs/node.md,
"Parameters on the bus"): the answer a cycle later, SET taken in STANDBY
with the key only, every refusal answered with its reason and counted."""
import pytest

from biped_hil.bus import params_bus, protocol, secoc

from bindings import fwapp

VALUE = protocol.database().get_message_by_name("PARAM_VALUE").frame_id
STATUS = params_bus.STATUS
NAMES = [r["name"] for r in params_bus.rows()]


def _answer(app: fwapp.App, index: int, request_cycle: dict) -> dict:
    """The answer comes at the end of the cycle after the request's."""
    assert VALUE not in request_cycle, "a parameter answer shares no cycle with its request"
    reply = app.step()[VALUE]
    assert reply["pv_index"] == index and reply["pv_count"] == len(NAMES)
    if reply["pv_status"] != 1:
        assert reply["pv_name_hash"] == params_bus.fnv1a(NAMES[index])
    return reply


def _get(app, name):
    app.begin()
    app.feedback()
    app.counter = getattr(app, "counter", 0) + 1
    index = NAMES.index(name) if name in NAMES else 4000
    app.rx(*protocol.encode("PARAM_GET", {"pg_counter": app.counter & 0xFF, "pg_index": index}))
    return _answer(app, index, app.end())


def _set(app, name, value, key=fwapp.TEST_KEY, freshness=None):
    app.begin()
    app.feedback()
    app.sender.counter = (app.sender.counter + 1) & 0xFF
    app.sender.freshness = max(app.cycle, app.sender.freshness + 1) if freshness is None else freshness
    index = NAMES.index(name) if name in NAMES else 4000
    app.rx(*secoc.sign(key, {"ps_counter": app.sender.counter, "ps_index": index, "ps_value": value},
                       app.sender.freshness, message=secoc.PARAM_SET))
    return _answer(app, index, app.end())


def test_a_row_is_read_and_set_in_standby(built):
    app = fwapp.App(autostart=False)
    app.step()
    got = _get(app, "zmp_comp.k_gain")
    assert STATUS[got["pv_status"]] == "OK" and got["pv_value"] == pytest.approx(3.0) and got["pv_settable"] == 1
    done = _set(app, "zmp_comp.k_gain", 5.5)
    assert STATUS[done["pv_status"]] == "OK" and done["pv_value"] == pytest.approx(5.5)
    assert _get(app, "zmp_comp.k_gain")["pv_value"] == pytest.approx(5.5)
    # What follows from a row is derived again: the base stiffness from w.
    assert STATUS[_set(app, "walk_ctrl.base_omega_rad_s.x", 4.0)["pv_status"]] == "OK"
    steps = _get(app, "gait.n_steps")
    assert steps["pv_integer"] == 1 and steps["pv_value"] == 12


@pytest.mark.parametrize("name,value,why", [
    ("zmp_comp.k_gain", 700.0, "OUT_OF_RANGE"),
    ("zmp_comp.k_gain", float("nan"), "OUT_OF_RANGE"),
    ("gait.n_steps", 2.5, "NOT_WHOLE"),
    ("walk_ctrl.dt_s", 0.002, "DERIVED"),
    ("fw_app.foot.toe_m", 0.03, "FOOT"),
    ("no.such_row", 1.0, "NO_SUCH_PARAM"),
])
def test_a_bad_set_is_refused_with_its_reason_and_changes_nothing(built, name, value, why):
    app = fwapp.App(autostart=False)
    app.step()
    r = _set(app, name, value)
    assert STATUS[r["pv_status"]] == why
    if name in NAMES:
        before = _get(fwapp.App(autostart=False), name)["pv_value"]
        assert r["pv_value"] == pytest.approx(before)


def test_set_is_refused_out_of_standby_and_without_the_key(built):
    app = fwapp.App(autostart=False)
    app.step()
    assert STATUS[_set(app, "zmp_comp.k_gain", 4.0, key=bytes(16))["pv_status"]] == "UNAUTHENTIC"
    assert app.counters["cmd_forged"] == 1
    assert STATUS[_set(app, "zmp_comp.k_gain", 4.0, freshness=app.cycle + 5000)["pv_status"]] == "UNAUTHENTIC"
    assert app.counters["cmd_stale"] == 1
    app.sender.freshness = app.cycle                # the harness's own stamps again
    app.command(fc_command=1)                      # STAND
    app.step()
    assert app.state == 1
    assert STATUS[_set(app, "zmp_comp.k_gain", 4.0)["pv_status"]] == "NOT_STANDBY"
    assert _get(app, "zmp_comp.k_gain")["pv_value"] == pytest.approx(3.0)
    keyless = fwapp.App(autostart=False, key=None)
    keyless.step()
    assert STATUS[_set(keyless, "zmp_comp.k_gain", 4.0)["pv_status"]] == "UNAUTHENTIC"


def test_a_set_shares_freshness_with_fw_cmd_so_neither_replays_the_other(built):
    app = fwapp.App(autostart=False)
    app.step()
    assert STATUS[_set(app, "zmp_comp.k_gain", 4.0, freshness=app.cycle + 50)["pv_status"]] == "OK"
    app.begin()
    app.feedback()
    app.rx(*secoc.sign(fwapp.TEST_KEY, {"fc_counter": 77, "fc_command": 1}, app.cycle + 10))   # older than the SET
    app.end()
    assert app.counters["cmd_replayed"] == 1 and app.state == 0


def test_a_short_set_is_counted_and_two_requests_in_a_cycle_get_the_latest_answer(built):
    app = fwapp.App(autostart=False)
    app.step()
    app.begin()
    app.feedback()
    can_id, data = secoc.sign(fwapp.TEST_KEY, {"ps_counter": 1, "ps_index": 0, "ps_value": 1.0}, app.cycle,
                              message=secoc.PARAM_SET)
    app.rx(can_id, data[:12])
    app.rx(*protocol.encode("PARAM_GET", {"pg_counter": 9, "pg_index": 0}))
    app.rx(*protocol.encode("PARAM_GET", {"pg_counter": 9, "pg_index": 3}))   # the same counter: no matter
    app.end()
    assert app.counters["cmd_mac_short"] == 1 and app.counters["rx_stale"] == 0
    assert app.step()[VALUE]["pv_index"] == 3
    # Another asker's SET, with the first one's alive counter: its freshness is what counts.
    assert STATUS[_set(app, "zmp_comp.k_gain", 4.0)["pv_status"]] == "OK"
    app.sender.counter -= 1
    assert STATUS[_set(app, "zmp_comp.k_gain", 4.5)["pv_status"]] == "OK"


def test_an_authentic_sets_answer_outranks_a_get_and_a_forgery_in_its_cycle(built):
    app = fwapp.App(autostart=False)
    app.step()
    app.begin()
    app.feedback()
    index = NAMES.index("zmp_comp.k_gain")
    app.sender.counter += 1
    app.rx(*secoc.sign(fwapp.TEST_KEY, {"ps_counter": app.sender.counter, "ps_index": index, "ps_value": 6.0},
                       app.cycle, message=secoc.PARAM_SET))
    app.rx(*protocol.encode("PARAM_GET", {"pg_counter": 1, "pg_index": 0}))
    app.rx(*secoc.sign(bytes(16), {"ps_counter": 99, "ps_index": index, "ps_value": 1.0}, app.cycle + 1,
                       message=secoc.PARAM_SET))
    reply = _answer(app, index, app.end())
    assert STATUS[reply["pv_status"]] == "OK" and reply["pv_value"] == pytest.approx(6.0)


def test_a_request_every_cycle_gets_an_answer_every_cycle(built):
    app = fwapp.App(autostart=False)
    app.step()
    answers = []
    for k in range(6):
        app.begin()
        app.feedback()
        app.rx(*protocol.encode("PARAM_GET", {"pg_counter": k, "pg_index": k}))
        out = app.end()
        answers.append(out[VALUE]["pv_index"] if VALUE in out else None)
    assert answers == [None, 0, 1, 2, 3, 4]
