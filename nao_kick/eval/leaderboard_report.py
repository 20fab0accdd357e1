"""A leaderboard run's reports: ``leaderboard.md``, ``.csv`` and ``.json`` (each naming the protocol, its version
and digest; the Markdown and JSON also the commit and the command) and,
with matplotlib, the plots: direction-error distributions per entry, success over the ball's offset from the
kick spot, and (``spl-best-kick``) every attempt's rest point on the SPL field.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from nao_kick.eval.leaderboard import HEADER_FILE, load_rows, protocol_from_header
from nao_kick.eval.metrics import aggregate
from nao_kick.eval.protocols import Protocol
from nao_kick.eval.report import format_number, format_rate
from nao_kick.jsonio import write_json_atomic
from nao_kick.robot import nao_v5 as nao

RATE_COLUMNS = ("entry", "condition", "runs", "success", "falls", "direction error median", "direction error p90",
                "rest distance to target median", "time to contact median", "ball speed median")
CSV_COLUMNS = ("protocol", "version", "digest", *RATE_COLUMNS, "spl score cm")


FIELD_HALF = (nao.FIELD_LENGTH / 2, nao.FIELD_WIDTH / 2)  # [m] the field's half length and half width


def rest_point(row: dict, proto: Protocol) -> tuple[float, float]:
    """Where an attempt's ball stopped (field coordinates [m]), or where it crossed the field line if it left
    the field (the protocol's rule); the start if it did not move."""
    x0, y0 = proto.ball_world_xy
    travel, offset = row["ball_travel_m"], row["direction_offset_deg"]  # None (JSON) or NaN where undefined
    if travel is None or offset is None or not (math.isfinite(travel) and math.isfinite(offset)):
        return x0, y0
    angle = math.radians(row["target_direction_deg"] + offset)
    dx, dy = travel * math.cos(angle), travel * math.sin(angle)
    hx, hy = FIELD_HALF
    s = 1.0  # the share of the path inside the field
    for d, p, h in ((dx, x0, hx), (dy, y0, hy)):
        if d > 0:
            s = min(s, (h - p) / d)
        elif d < 0:
            s = min(s, (-h - p) / d)
    return x0 + s * dx, y0 + s * dy


def attempt_score(row: dict, proto: Protocol) -> float:
    """An SPL attempt's score [m]: its rest point's distance to the target; a void attempt (more than one
    touch) the ball's start distance to it."""
    target = next((t for t in proto.targets if t.label == row["target"]), None)
    if target is None:
        raise ValueError(f"protocol {proto.name!r} has no target {row['target']!r}")
    tx, ty = target.point(proto.ball_world_xy)
    if row["ball_contacts"] > 1:
        return target.distance_m
    x, y = rest_point(row, proto)
    return math.hypot(x - tx, y - ty)


def spl_scores(rows: list[dict], proto: Protocol) -> dict[str, dict]:
    """Per entry: the best attempt per target [m] and the total [cm] (lower is better); an entry without an
    attempt at every target has no total (None)."""
    out: dict[str, dict] = {}
    for row in rows:
        best = out.setdefault(row["entry"], {"targets": {}})["targets"]
        score = attempt_score(row, proto)
        best[row["target"]] = min(best.get(row["target"], math.inf), score)
    for entry in out.values():
        complete = all(t.label in entry["targets"] for t in proto.targets)
        entry["score_cm"] = 100.0 * sum(entry["targets"].values()) if complete else None
    return out


def tables(out_dir: Path) -> dict:
    """The aggregates of a run folder: per entry × condition (rates with Wilson intervals) and, for
    ``spl-best-kick``, the scores."""
    header = json.loads((Path(out_dir) / HEADER_FILE).read_text())
    proto = protocol_from_header(header)
    rows = load_rows(out_dir)
    groups: dict[tuple[str, int], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["entry"], row["condition"]), []).append(row)
    expected = proto.runs_per_condition
    result = {"protocol": header["protocol"], "provenance": header["provenance"], "rows": [],
              "complete": all(len(g) == expected for g in groups.values())
              and len(groups) == len(header["entries"]) * len(proto.conditions)}
    for (entry, c), group in sorted(groups.items()):
        result["rows"].append({"entry": entry, "condition": proto.conditions[c].label, "aggregate": aggregate(group)})
    if proto.scoring == "spl-best-kick":
        result["spl_best_kick"] = spl_scores(rows, proto)
    return result


def _rate_rows(result: dict) -> list[list[str]]:
    out = []
    for r in result["rows"]:
        a = r["aggregate"]
        out.append([r["entry"], r["condition"], str(a["episodes"]),
                    format_rate(a["success_rate"], a["success_rate_ci95"]),
                    format_rate(a["fall_rate"], a["fall_rate_ci95"]),
                    format_number(a["direction_error_deg_median"], "°"),
                    format_number(a["direction_error_deg_p90"], "°"),
                    format_number(a["rest_distance_to_target_m_median"], "m", 2),
                    format_number(a["time_to_contact_s_median"], "s", 2),
                    format_number(a["ball_speed_mps_median"], "m/s", 2)])
    return out


def markdown(result: dict, command: str) -> str:
    p, prov = result["protocol"], result["provenance"]
    lines = [f"Protocol `{p['name']}` version {p['version']} (definition sha256 {p['digest'][:12]}…), commit "
             f"{(prov.get('commit') or '?')[:10]}{' (dirty)' if prov.get('dirty') else ''}, "
             f"{'complete' if result['complete'] else 'INCOMPLETE'}; rates with Wilson 95 % intervals. "
             f"Made by `{command}`.", ""]
    if "spl_best_kick" in result:
        targets = [t["label"] for t in p["definition"]["targets"]]
        lines += ["| entry | score [cm] (lower is better) | " + " | ".join(f"best {t} [m]" for t in targets) + " |",
                  "|" + "---|" * (2 + len(targets))]
        ranked = sorted(result["spl_best_kick"].items(),
                        key=lambda kv: (kv[1]["score_cm"] is None, kv[1]["score_cm"] or 0.0))
        for entry, s in ranked:
            total = "– (a target not attempted)" if s["score_cm"] is None else f"{s['score_cm']:.0f}"
            lines.append(f"| {entry} | {total} | "
                         + " | ".join(format_number(s["targets"].get(t), "", 2).strip() for t in targets) + " |")
        lines.append("")
    lines += ["| " + " | ".join(RATE_COLUMNS) + " |", "|" + "---|" * len(RATE_COLUMNS)]
    lines += ["| " + " | ".join(r) + " |" for r in _rate_rows(result)]
    return "\n".join(lines) + "\n"


def write_reports(out_dir: Path, command: str, plots: bool = True) -> list[Path]:
    """Write ``leaderboard.md/.csv/.json`` (and the plots when matplotlib is installed) into ``out_dir``."""
    out_dir = Path(out_dir)
    result = tables(out_dir)
    result["command"] = command
    written = [write_json_atomic(out_dir / "leaderboard.json", result)]
    (out_dir / "leaderboard.md").write_text(markdown(result, command))
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(CSV_COLUMNS)
    p, spl = result["protocol"], result.get("spl_best_kick", {})
    for row in _rate_rows(result):
        score = spl.get(row[0], {}).get("score_cm")
        writer.writerow([p["name"], p["version"], p["digest"], *row, "" if score is None else f"{score:.1f}"])
    (out_dir / "leaderboard.csv").write_text(buffer.getvalue())
    written += [out_dir / "leaderboard.md", out_dir / "leaderboard.csv"]
    if plots:
        try:
            from nao_kick.eval import leaderboard_plots
        except ImportError:  # matplotlib is an optional extra
            return written
        written += leaderboard_plots.plot_all(out_dir, result)
    return written
