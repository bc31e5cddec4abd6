"""The sensors' own faults (docs/faults.md, "The sensors"): noise, bias and
latency, played by the plant's device models and given by a fault plan's
[faults.sensors] as plant parameters. Judged on what the devices put on
the bus against the plant's truth."""
import json

import numpy as np
import pytest

from biped_hil.config import faults
from biped_hil.judge import gait_metrics
from conftest import ROOT, run

INPROC = ROOT / "build" / "biped-inproc"
HIL = ROOT / ".venv" / "bin" / "biped-hil"
IMU_DATA = 0x1A0
PITCH_LSB_RAD = 1e-4        # IMU_DATA's imu_pitch scale (protocol/biped.dbc)


def _walk(out, *params):
    out.mkdir(parents=True, exist_ok=True)
    r = run([INPROC, "--out", out, "--quiet", "--duration", "1.5", "--mode", "walk", "--bus-log", out / "bus.log",
             *[a for p in params for a in ("--param", p)]])
    assert r.returncode == 0, r.stderr
    return out


def _pitch_error_by_lag(out, lags=range(-2, 4)) -> dict[int, float]:
    """The IMU's pitch under each cycle's counter against the true pitch
    `lag` cycles earlier: the largest difference, per lag."""
    truth = np.genfromtxt(out / "truth.csv", delimiter=",", names=True)
    true = dict(zip(np.round(truth["t"] / 1e-3).astype(int).tolist(), truth["base_pitch"].tolist()))
    imu = gait_metrics.by_cycle(out / "bus.log", IMU_DATA)
    pairs = list(zip(imu.cycle.tolist(), imu.signals["imu_pitch"].tolist()))[10:]
    return {lag: max(abs(p - true[k - lag]) for k, p in pairs if k - lag in true) for lag in lags}


@pytest.mark.parametrize("delay", [1, 3])
def test_the_sensors_report_what_they_measured_delay_cycles_before(tmp_path, built, delay):
    prompt = _pitch_error_by_lag(_walk(tmp_path / "d0"))
    late = _pitch_error_by_lag(_walk(tmp_path / "dn", f"sensor_delay_cycles={delay}"), range(-2, 6))
    lag0 = min(prompt, key=prompt.get)
    # Each matches the truth to the frame's resolution at exactly one lag, delay cycles apart.
    assert prompt[lag0] <= PITCH_LSB_RAD / 2 + 1e-9
    assert min(late, key=late.get) == lag0 + delay and late[lag0 + delay] <= PITCH_LSB_RAD / 2 + 1e-9
    assert late[lag0] > 3 * PITCH_LSB_RAD


def test_no_delay_no_noise_is_the_default_walk_to_the_byte(tmp_path, built):
    a = _walk(tmp_path / "a")
    b = _walk(tmp_path / "b", "sensor_delay_cycles=0", "noise_enc_rad=0")
    assert (a / "truth.csv").read_bytes() == (b / "truth.csv").read_bytes()
    assert (a / "bus.log").read_bytes() == (b / "bus.log").read_bytes()


def test_a_sensor_plan_is_plant_parameters_and_no_bus_rule(tmp_path, built):
    f = tmp_path / "s.toml"
    f.write_text("format = 1\n[faults.sensors]\nnoise_enc_rad = 1e-3\nsensor_delay_cycles = 1\n")
    plan = faults.load(f)
    assert plan.rules == [] and not plan.on_bus and plan.args() == []
    assert plan.plant_args() == ["--param", "noise_enc_rad=0.001", "--param", "sensor_delay_cycles=1"]


def test_run_records_the_sensors_it_ran_with(tmp_path, built):
    out = tmp_path / "run"
    plan = ROOT / "scenarios" / "faults" / "noisy_delayed.toml"
    r = run([HIL, "run", "--scenario", "walk", "--transport", "inprocess", "--duration", "2", "--quiet",
             "--out", out, "--faults", plan])
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["sensors"] == faults.load(plan).sensors and s["sensors"]["sensor_delay_cycles"] == 1
    assert s["faults"] is None and not (out / "faults.json").exists()     # no bus rule: no gateway, no layer
    assert not s["fell"] and s["bus_frames_missing"] == 0
