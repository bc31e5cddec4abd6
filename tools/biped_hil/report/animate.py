"""`biped-hil animate DIR`: the session in DIR as a moving stick figure.

It draws from the plant's truth.csv (the bodies, the true ZMP, the foot
forces, the push) and from the bus record (the sensed ZMP and the
compensator's state from FW_STATUS), with the bodies' dimensions from
plant.json. The camera follows the base. Real time by default; --speed 2
plays twice as fast. The file is an MP4 where ffmpeg is installed, else a
GIF (or --format chooses).
"""
from __future__ import annotations

import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

from ..progress import Progress
from ..config.foot import Foot, band_m, of_session
from ..judge.trace import load_trace

FPS = 25
# The view: metres either side of the base, and the height range.
HALF_WIDTH_M = 0.6
Z_RANGE_M = (-0.06, 0.85)
# The foot force bars' scale: one and a half times the robot's weight.
BAR_FULL_N = 250.0
PUSH_ARROW_M_PER_N = 0.01
EXIT_USAGE = 2


@dataclass
class Run:
    t: "object"
    truth: "object"          # truth.csv, a numpy structured array
    geometry: dict
    sensed_zmp_x: "object"    # absolute, m (NaN where undefined)
    band_centre_x: "object"   # the supporting ankle in single support proper, else NaN
    comp_active: "object"
    fall_time_s: float | None # the plant's fall, if it fell
    foot: Foot                # the band's edges relative to that ankle



def load(run_dir: Path) -> Run:
    """The session's files; FileNotFoundError or ValueError name what is wrong."""
    import json

    import numpy as np
    for name in ("truth.csv", "bus.log", "plant.json"):
        if not (run_dir / name).is_file():
            raise FileNotFoundError(2, "missing", str(run_dir / name))
    plant = json.loads((run_dir / "plant.json").read_text())
    geometry = plant.get("geometry")
    if geometry is None:
        raise ValueError(f"{run_dir / 'plant.json'} has no geometry: it is from an older biped-sim; run the session again")
    tr = load_trace(run_dir)
    n = min(len(tr.t), len(tr.truth["t"]))
    if n == 0:
        raise ValueError(f"{run_dir} holds no complete cycle")
    truth = tr.truth[:n]
    # The ankle the firmware measures the ZMP against, from the plant's own
    # true ZMP and its offset to that ankle: the sensed ZMP in world x.
    ankle = truth["zmp_x_true"] - tr.true_zmp_rel_m[:n]
    return Run(t=tr.t[:n], truth=truth, geometry=geometry, sensed_zmp_x=ankle + tr.zmp_rel_m[:n],
               band_centre_x=np.where(tr.ss[:n], ankle, np.nan), comp_active=tr.comp_active[:n],
               fall_time_s=plant["fall_time_s"] if plant.get("fell") else None, foot=of_session(run_dir))


def _axes_of(pitch):
    """Forward and up unit vectors of a body at this pitch."""
    import numpy as np
    return np.array([np.cos(pitch), -np.sin(pitch)]), np.array([np.sin(pitch), np.cos(pitch)])


def body_outlines(run: Run, k: int) -> list:
    """Polylines (N x 2 arrays) of the robot at cycle k: the base box, each
    leg's thigh and shank, each foot's box down to its sole."""
    import numpy as np
    g, d = run.geometry, run.truth
    lines = []
    fwd, up = _axes_of(d["base_pitch"][k])
    c = np.array([d["base_x"][k], d["base_z"][k]])
    hl, hh = 0.5 * g["base_length_m"], 0.5 * g["base_height_m"]
    lines.append(np.array([c + a * hl * fwd + b * hh * up for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))]))
    for side in ("l", "r"):
        for link, length in (("thigh", g["thigh_len_m"]), ("shank", g["shank_len_m"])):
            _, u = _axes_of(d[f"{link}_{side}_pitch"][k])
            m = np.array([d[f"{link}_{side}_x"][k], d[f"{link}_{side}_z"][k]])
            lines.append(np.array([m + 0.5 * length * u, m - 0.5 * length * u]))
        lines.append(_foot_outline(g, d, side, k))
    return lines


def _foot_outline(g: dict, d: dict, side: str, k: int):
    """The foot as its box: the ankle above the sole, heel to toe."""
    import numpy as np
    fwd, up = _axes_of(d[f"foot_{side}_pitch"][k])
    com = np.array([d[f"foot_{side}_x"][k], d[f"foot_{side}_z"][k]])
    cx = 0.5 * (g["sole_toe_m"] - g["sole_heel_m"])
    ankle = com - cx * fwd + 0.5 * g["ankle_height_m"] * up
    heel = ankle - g["sole_heel_m"] * fwd - g["ankle_height_m"] * up
    toe = ankle + g["sole_toe_m"] * fwd - g["ankle_height_m"] * up
    return np.array([ankle, heel, toe, ankle])


class Animator:
    """One figure, updated frame by frame: draw(k) sets every artist to cycle k."""

    def __init__(self, run: Run, title: str = ""):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.patches import Rectangle
        self.run = run
        self.fig = plt.figure(figsize=(9, 6), dpi=100)
        ax = self.ax = self.fig.add_axes((0.07, 0.09, 0.66, 0.84))
        ax.set_aspect("equal")
        ax.set_ylim(*Z_RANGE_M)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.set_title(title, fontsize=9)
        ax.axhspan(Z_RANGE_M[0], 0.0, color="0.8", lw=0)
        ax.axhspan(0.0, run.geometry["pad_thickness_m"], color="tab:olive", alpha=0.6, lw=0, label="pad")
        self.band = ax.add_patch(Rectangle((0.0, Z_RANGE_M[0]), band_m(),
                                           Z_RANGE_M[1] - Z_RANGE_M[0], color="tab:red", alpha=0.12, lw=0,
                                           label="ZMP band (single support)"))
        # The base, then the left leg's thigh, shank and foot, then the right's:
        # each leg in its bar's colour.
        colours = ["0.15"] + ["tab:green"] * 3 + ["tab:purple"] * 3
        self.links = [ax.plot([], [], "-", color=c, lw=2.5)[0] for c in colours]
        self.true_zmp, = ax.plot([], [], "^", color="tab:blue", ms=9, label="true ZMP (plant)")
        self.sensed_zmp, = ax.plot([], [], "v", color="tab:orange", ms=9, label="sensed ZMP (FW_STATUS)")
        self.push = ax.annotate("", xy=(0, 0), xytext=(0, 0),
                                arrowprops=dict(arrowstyle="->", color="tab:red", lw=2.5))
        ax.plot([], [], "-", color="tab:red", lw=2.5, label="push")
        self.text = ax.text(0.01, 0.98, "", transform=ax.transAxes, va="top", fontsize=9, family="monospace")
        self.fall = ax.text(0.6, 0.98, "", transform=ax.transAxes, ha="center", va="top", color="tab:red",
                            fontsize=10, bbox=dict(facecolor="white", edgecolor="none", alpha=0.8))
        # The top of the trunk, so that a base turned over shows it.
        self.head, = ax.plot([], [], "o", color="0.15", ms=7)
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
        bars = self.fig.add_axes((0.80, 0.12, 0.15, 0.36))
        self.bars = bars.bar([0, 1], [0, 0], width=0.6, color=["tab:green", "tab:purple"])
        bars.set_xticks([0, 1], ["left", "right"])
        bars.set_ylim(0, BAR_FULL_N)
        bars.set_title("foot Fz (N)", fontsize=8)
        bars.tick_params(labelsize=8)

    def draw(self, k: int) -> None:
        import numpy as np
        r, d = self.run, self.run.truth
        x0 = float(d["base_x"][k])
        self.ax.set_xlim(x0 - HALF_WIDTH_M, x0 + HALF_WIDTH_M)
        for line, pts in zip(self.links, body_outlines(r, k)):
            line.set_data(pts[:, 0], pts[:, 1])
        self._zmp(k)
        for bar, side in zip(self.bars, ("l", "r")):
            bar.set_height(max(0.0, float(d[f"fz_{side}"][k])))
        f = float(d["push_fx"][k])
        self.push.set_visible(f != 0.0)
        if f != 0.0:
            tip = np.array([x0, float(d["base_z"][k])])
            self.push.xy = tuple(tip)
            self.push.set_position(tuple(tip - np.array([f * PUSH_ARROW_M_PER_N, 0.0])))
        comp = "ACTIVE" if r.comp_active[k] else "idle"
        self.text.set_text(f"t = {r.t[k]:6.3f} s\ncompensator {comp}" + (f"\npush {f:+.0f} N" if f else ""))
        fell = r.fall_time_s is not None and r.t[k] >= r.fall_time_s
        self.fall.set_text(f"FELL at {r.fall_time_s:.2f} s:\nwhat follows is outside the plant's model" if fell else "")
        _, up = _axes_of(d["base_pitch"][k])
        top = np.array([x0, float(d["base_z"][k])]) + 0.5 * r.geometry["base_height_m"] * up
        self.head.set_data([top[0]], [top[1]])

    def _zmp(self, k: int) -> None:
        import numpy as np
        r, d = self.run, self.run.truth
        # The true ZMP below the ground line, the sensed one above it.
        for marker, x, z in ((self.true_zmp, d["zmp_x_true"][k], -0.02),
                             (self.sensed_zmp, r.sensed_zmp_x[k], 0.03)):
            marker.set_data([x] if np.isfinite(x) else [], [z] if np.isfinite(x) else [])
        c = r.band_centre_x[k]
        self.band.set_visible(bool(np.isfinite(c)))
        if np.isfinite(c):
            self.band.set_x(c + r.foot.rear_m)

    def close(self) -> None:
        import matplotlib.pyplot as plt
        plt.close(self.fig)


def frame_cycles(run: Run, speed: float) -> list[int]:
    """The cycles shown, one per frame: FPS frames per second of wall time."""
    import numpy as np
    step_s = speed / FPS
    times = np.arange(run.t[0], run.t[-1] + 1e-9, step_s)
    return [int(i) for i in np.searchsorted(run.t, times - 1e-9).clip(0, len(run.t) - 1)]


def encoder(fmt: str) -> str:
    if fmt != "auto":
        return fmt
    return "mp4" if shutil.which("ffmpeg") else "gif"


def write(run: Run, path: Path, speed: float = 1.0, title: str = "", quiet: bool = False) -> int:
    """Writes the animation; returns its frame count."""
    from matplotlib import animation
    frames = frame_cycles(run, speed)
    anim = Animator(run, title)
    writer = (animation.FFMpegWriter(fps=FPS, bitrate=1800) if path.suffix == ".mp4"
              else animation.PillowWriter(fps=FPS))
    try:
        with writer.saving(anim.fig, str(path), dpi=100), Progress(len(frames), "animate", " frames", quiet) as bar:
            for k in frames:
                anim.draw(k)
                writer.grab_frame()
                bar.advance()
    finally:
        anim.close()
    return len(frames)


def main(args) -> int:
    run_dir: Path = args.dir
    if not 0.05 <= args.speed <= 20.0:
        print("biped-hil animate: --speed needs 0.05..20", file=sys.stderr)
        return EXIT_USAGE
    try:
        run = load(run_dir)
    except FileNotFoundError as e:
        print(f"biped-hil animate: {e.filename} is missing; give the folder of a session "
              f"(biped-hil run --out DIR)", file=sys.stderr)
        return EXIT_USAGE
    except (ValueError, KeyError) as e:
        print(f"biped-hil animate: {run_dir} is unreadable: {e}", file=sys.stderr)
        return EXIT_USAGE
    fmt = encoder(args.format)
    path = args.output or run_dir / f"walk.{fmt}"
    if path.suffix not in (".gif", ".mp4"):
        print(f"biped-hil animate: {path} needs the suffix .gif or .mp4", file=sys.stderr)
        return EXIT_USAGE
    if path.suffix == ".mp4" and not shutil.which("ffmpeg"):
        print("biped-hil animate: an MP4 needs ffmpeg (apt-get install ffmpeg); or use --format gif", file=sys.stderr)
        return EXIT_USAGE
    n = write(run, path, args.speed, title=args.title or run_dir.name, quiet=args.quiet)
    print(f"animate: {path} ({n} frames, {path.stat().st_size / 1e6:.1f} MB)")
    return 0
