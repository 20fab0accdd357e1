"""The leaderboard's plots (matplotlib, the ``plots`` extra), PNGs in the run folder:

- ``direction_error.png``: each entry's direction-error distribution (balls that moved);
- ``success_vs_offset.png``: each entry's success rate over the ball's offset from its kick spot (the
  standard tolerance box, 4 × 4 cells);
- ``spl_field.png`` (``spl-best-kick``): the SPL field with its lines, the targets, the ball and every attempt's
  rest point.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from nao_kick.env.kick_metrics import DIRECTION_TOLERANCE_DEG
from nao_kick.env.scenario import KickScenario
from nao_kick.eval.leaderboard import HEADER_FILE, load_rows, protocol_from_header
from nao_kick.eval.leaderboard_report import FIELD_HALF, rest_point
from nao_kick.eval.protocols import Protocol
from nao_kick.robot import nao_v5 as nao

OFFSET_BINS = 4


def _by_entry(rows: list[dict]) -> dict[str, list[dict]]:
    """Rows by entry, or by entry and condition where the protocol has several conditions."""
    several = len({r["condition"] for r in rows}) > 1
    out: dict[str, list[dict]] = {}
    for row in rows:
        out.setdefault(f"{row['entry']}\n{row['condition_label']}" if several else row["entry"], []).append(row)
    return dict(sorted(out.items()))


def direction_error(rows: list[dict], path: Path) -> Path:
    groups = _by_entry(rows)
    fig, ax = plt.subplots(figsize=(1.6 + 1.4 * len(groups), 3.6))
    data = [[r["direction_error_deg"] for r in g if r.get("ball_moved") and r["direction_error_deg"] is not None]
            for g in groups.values()]
    ax.boxplot([d if d else [math.nan] for d in data], tick_labels=list(groups), showfliers=True)
    ax.axhline(DIRECTION_TOLERANCE_DEG, color="tab:red", lw=0.8, ls="--",
               label=f"success bound ({DIRECTION_TOLERANCE_DEG:g}°)")
    ax.set_ylabel("direction error [deg]")
    ax.set_title("Direction error (balls that moved)")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def success_vs_offset(rows: list[dict], path: Path) -> Path:
    scenario = KickScenario()
    groups = _by_entry(rows)
    fig, axes = plt.subplots(1, len(groups), figsize=(2.9 * len(groups) + 1.6, 3.4), squeeze=False, sharey=True,
                             layout="constrained")
    x_edges = np.linspace(*scenario.offset_x, OFFSET_BINS + 1)
    y_edges = np.linspace(*scenario.offset_y, OFFSET_BINS + 1)
    image = None
    for ax, (entry, group) in zip(axes[0], groups.items(), strict=True):
        hits, counts = np.zeros((OFFSET_BINS, OFFSET_BINS)), np.zeros((OFFSET_BINS, OFFSET_BINS))
        for r in group:
            spot = scenario.nominal_spot(r["foot"])
            i = np.clip(np.searchsorted(x_edges, r["ball_x_m"] - spot[0]) - 1, 0, OFFSET_BINS - 1)
            j = np.clip(np.searchsorted(y_edges, r["ball_y_m"] - spot[1]) - 1, 0, OFFSET_BINS - 1)
            counts[i, j] += 1
            hits[i, j] += bool(r["is_success"])
        rate = np.where(counts > 0, hits / np.maximum(counts, 1), np.nan)
        image = ax.imshow(rate, origin="lower", vmin=0, vmax=1, cmap="viridis", aspect="auto",
                          extent=(1000 * y_edges[0], 1000 * y_edges[-1], 1000 * x_edges[0], 1000 * x_edges[-1]))
        for i in range(OFFSET_BINS):
            for j in range(OFFSET_BINS):
                yc, xc = 500 * (y_edges[j] + y_edges[j + 1]), 500 * (x_edges[i] + x_edges[i + 1])
                ax.text(yc, xc, f"{int(hits[i, j])}/{int(counts[i, j])}", ha="center", va="center", fontsize=7,
                        color="white")
        ax.invert_xaxis()  # + y (left) on the left, as seen from above with the robot facing up
        ax.set_title(entry, fontsize=9)
        ax.set_xlabel("ball y offset [mm] (+ left)")
    axes[0][0].set_ylabel("ball x offset [mm] (+ ahead)")
    fig.colorbar(image, ax=axes[0].tolist(), label="success rate", shrink=0.9)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _field(ax: plt.Axes) -> None:
    hl, hw = FIELD_HALF
    line = {"color": "white", "lw": 1.2}
    ax.add_patch(plt.Rectangle((-hl, -hw), 2 * hl, 2 * hw, fill=False, **line))
    ax.plot([0, 0], [-hw, hw], **line)
    ax.add_patch(plt.Circle((0, 0), nao.CENTER_CIRCLE_DIAMETER / 2, fill=False, **line))
    for sign in (-1, 1):
        for depth, width in (nao.GOAL_AREA, nao.PENALTY_AREA):
            x = sign * hl - (depth if sign > 0 else 0)
            ax.add_patch(plt.Rectangle((x if sign > 0 else -hl, -width / 2), depth, width, fill=False, **line))
        ax.plot(sign * (hl - nao.PENALTY_MARK_DISTANCE), 0, "+", color="white", ms=8)
    ax.set_facecolor("#2e7d32")
    ax.set_xlim(-hl - 0.3, hl + 0.3)
    ax.set_ylim(-hw - 0.3, hw + 0.3)
    ax.set_aspect("equal")


def spl_field(rows: list[dict], proto: Protocol, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(9, 6.4))
    _field(ax)
    bx, by = proto.ball_world_xy
    for t in proto.targets:
        tx, ty = t.point(proto.ball_world_xy)
        ax.plot(tx, ty, "x", color="red", ms=10, mew=2)
        right = tx > FIELD_HALF[0] - 1.0  # near the far line: the label goes left, inside the plot
        ax.annotate(t.label, (tx, ty), textcoords="offset points", xytext=(-6 if right else 6, -12 if right else 6),
                    ha="right" if right else "left", color="white", fontsize=8)
    ax.plot(bx, by, "o", color="white", ms=6, label="ball")
    markers = "osD^v<>"
    for k, (entry, group) in enumerate(_by_entry(rows).items()):
        points = np.array([rest_point(r, proto) for r in group])
        ax.plot(points[:, 0], points[:, 1], markers[k % len(markers)], ms=6, mfc="none", mew=1.5,
                label=f"{entry} (rest points)")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("SPL Best Kick: every attempt's rest point (out of the field: where it crossed the line)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_all(out_dir: Path, result: dict) -> list[Path]:
    rows = load_rows(out_dir)
    out_dir = Path(out_dir)
    written = [direction_error(rows, out_dir / "direction_error.png")]
    proto = protocol_from_header(json.loads((out_dir / HEADER_FILE).read_text()))
    if proto.scoring == "spl-best-kick":
        written.append(spl_field(rows, proto, out_dir / "spl_field.png"))
    else:
        written.append(success_vs_offset(rows, out_dir / "success_vs_offset.png"))
    return written
