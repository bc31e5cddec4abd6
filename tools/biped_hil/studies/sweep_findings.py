"""What a sweep found beyond its table: for each mode and direction, the
worst onset (the smallest largest-force-survived over the onsets) and how
its series ended, counted by cause: the plant's fall_reason, a run that
left the plant's model, or the force cap reached. Read from the series
alone, so the same on a local pool and a cluster."""
from __future__ import annotations

import collections

CAP = "reached the cap"                    # no fall up to --max-force
LEFT_MODEL = "left the model"              # the series stopped at an invalid run: unknown beyond


def ending(r) -> str:
    """How one series (a SeriesResult) ended."""
    if r.first_fall_n is not None:
        return r.fall_reason or "fell (no reason given)"
    if r.first_invalid_n is not None:
        return f"{LEFT_MODEL} ({', '.join(r.invalid_reasons or []) or 'no reason given'})"
    return CAP


def _groups(results) -> dict[tuple[str, int], list]:
    """The series per (mode, sign): pushes first, the modes in the sweep's order."""
    out: dict[tuple[str, int], list] = {}
    for r in results:
        out.setdefault((r.mode, r.sign), []).append(r)
    first = {m: i for i, m in reversed(list(enumerate(r.mode for r in results)))}
    return dict(sorted(out.items(), key=lambda kv: (-kv[0][1], first[kv[0][0]])))


def worst(results) -> list[dict]:
    """Per mode and direction: the smallest margin over the onsets, the
    onsets that have it, and how those series ended."""
    rows = []
    for (mode, sign), rs in _groups(results).items():
        low = min(r.max_survived_n for r in rs)
        at = sorted((r for r in rs if r.max_survived_n == low), key=lambda r: r.onset_s)
        rows.append({"mode": mode, "direction": "push" if sign > 0 else "pull", "worst_n": low,
                     "onsets_s": [r.onset_s for r in at], "endings": sorted({ending(r) for r in at})})
    return rows


def by_cause(results) -> list[dict]:
    """Per mode and direction: how many series ended in each way."""
    return [{"mode": mode, "direction": "push" if sign > 0 else "pull",
             "causes": dict(sorted(collections.Counter(ending(r) for r in rs).items()))}
            for (mode, sign), rs in _groups(results).items()]


def markdown(worst_rows: list[dict], cause_rows: list[dict]) -> str:
    lines = ["## The worst onset", "", "| mode | direction | worst margin (N) | at onset (s) | ended by |",
             "|---|---|---|---|---|"]
    for w in worst_rows:
        lines.append(f"| {w['mode']} | {w['direction']} | {w['worst_n']} | "
                     f"{', '.join(f'{o:.4f}' for o in w['onsets_s'])} | {'; '.join(w['endings'])} |")
    causes = sorted({c for row in cause_rows for c in row["causes"]})
    lines += ["", "## How the series ended, by cause", "",
              "Each series is one onset, mode and direction, 1 N up to its first fall; `fall_reason` is "
              "the plant's (docs/summary.md).", "",
              "| mode | direction | " + " | ".join(causes) + " |", "|---|---|" + "---|" * len(causes)]
    for row in cause_rows:
        lines.append(f"| {row['mode']} | {row['direction']} | "
                     + " | ".join(str(row["causes"].get(c, 0)) for c in causes) + " |")
    return "\n".join(lines) + "\n"


def draw_causes(ax, cause_rows: list[dict]) -> None:
    """Stacked bars: per mode and direction, its series by how they ended."""
    causes = sorted({c for row in cause_rows for c in row["causes"]})
    labels = [f"{row['mode']}\n{row['direction']}" for row in cause_rows]
    bottom = [0] * len(cause_rows)
    for i, cause in enumerate(causes):
        counts = [row["causes"].get(cause, 0) for row in cause_rows]
        ax.bar(range(len(cause_rows)), counts, bottom=bottom, color=f"C{i % 10}", label=cause)
        bottom = [b + c for b, c in zip(bottom, counts)]
    ax.set_xticks(range(len(cause_rows)), labels, fontsize=7)
    ax.set_ylim(0, max(bottom, default=0) * 1.45 + 0.5)        # headroom for the legend
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.set_ylabel("series (onsets)")
    ax.set_title("How each series ended", fontsize=9)
    ax.legend(fontsize=7, ncol=2)


def against_bound(results, bounds: dict) -> list[dict]:
    """Per onset: the stepping bound of each direction (studies/step_bound.py;
    bounds: {(onset_s, sign): Bound}), and each mode's margin over it."""
    rows: dict[float, dict] = {}
    for (onset, sign), b in bounds.items():
        d = "push" if sign > 0 else "pull"
        rows.setdefault(onset, {"onset_s": onset}).update({f"{d}_bound_n": b.force_n,
                                                           f"{d}_placement_n": b.placement_n})
    for r in results:
        b = bounds.get((r.onset_s, r.sign))
        if b is not None and b.force_n > 0:
            d = "push" if r.sign > 0 else "pull"
            rows[r.onset_s][f"{d}_{r.mode}_ratio"] = round(r.max_survived_n / b.force_n, 3)
    return [rows[o] for o in sorted(rows)]


def bound_markdown(rows: list[dict], modes: list[str]) -> str:
    lines = ["## Against the stepping bound", "",
             "The largest force a linear inverted pendulum recovers in one step within the node's stepping "
             "limits (swing speed, reach, the sole's centre-of-pressure reach; docs/recovery.md, \"The "
             "stepping bound\"): with the landing time free, and with the plan's landing time (placement "
             "alone); then each mode's margin over the bound.", ""]
    for d in ("push", "pull"):
        if not any(f"{d}_bound_n" in r for r in rows):
            continue
        lines += [f"| onset (s) | {d} bound (N) | placement alone (N) | "
                  + " | ".join(f"{m} / bound" for m in modes) + " |", "|---|---|---|" + "---|" * len(modes)]
        for r in rows:
            lines.append(f"| {r['onset_s']:.4f} | {r.get(f'{d}_bound_n', '—')} | {r.get(f'{d}_placement_n', '—')} | "
                         + " | ".join(str(r.get(f"{d}_{m}_ratio", "—")) for m in modes) + " |")
        lines.append("")
    return "\n".join(lines)


def against_clean(results, pairs: list[tuple[str, str]]) -> list[dict]:
    """Per onset: each faulted mode's margin over its clean twin's
    (pairs: [(faulted, clean)] mode names), push and pull; None where the
    clean one survived nothing."""
    got = {(r.onset_s, r.sign, r.mode): r.max_survived_n for r in results}
    rows = []
    for onset in sorted({r.onset_s for r in results}):
        row = {"onset_s": onset}
        for faulted, clean in pairs:
            for sign in (1, -1):
                f, c = got.get((onset, sign, faulted)), got.get((onset, sign, clean))
                if f is not None and c is not None:
                    row[f"{'push' if sign > 0 else 'pull'}_{faulted}_ratio"] = round(f / c, 3) if c > 0 else None
        rows.append(row)
    return rows


def clean_markdown(rows: list[dict], pairs: list[tuple[str, str]], plan: str) -> str:
    cols = [(d, f) for f, _ in pairs for d in ("push", "pull") if any(f"{d}_{f}_ratio" in r for r in rows)]
    lines = ["## Under the fault plan", "",
             f"Each +faults mode ran under `{plan}`; its margin over the same mode's without it, per onset "
             "and direction.", "",
             "| onset (s) | " + " | ".join(f"{d}, {f} / {f.removesuffix('+faults')}" for d, f in cols) + " |",
             "|---|" + "---|" * len(cols)]
    for r in rows:
        lines.append(f"| {r['onset_s']:.4f} | " + " | ".join(str(r.get(f"{d}_{f}_ratio", "—")) for d, f in cols) + " |")
    ratios = [r[f"{d}_{f}_ratio"] for r in rows for d, f in cols if r.get(f"{d}_{f}_ratio") is not None]
    if ratios:
        lines += ["", f"The smallest ratio: {min(ratios)}."]
    return "\n".join(lines) + "\n"
