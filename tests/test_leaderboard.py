"""The leaderboard: versioned protocols, a runner that survives interruption, Ray ≡ local, SPL scoring, reports."""

from __future__ import annotations

import dataclasses
import fcntl
import json
import math
import shutil

import numpy as np
import pytest
from leaderboard_entries import MARKER_ENV

from nao_kick.eval import leaderboard
from nao_kick.eval.leaderboard_report import attempt_score, rest_point, spl_scores, write_reports
from nao_kick.eval.protocols import PROTOCOLS, PUBLISHED, Condition, Protocol, protocol
from nao_kick.robot import nao_v5 as nao

TINY = Protocol("tiny", 1, (Condition("oracle, nominal robot", ball_obs="oracle", randomize=0.0),), episodes=6,
                seed=100)
ENTRY = "leaderboard_entries:stand_with_interrupts"


def _by_key(rows: list[dict]) -> dict[str, dict]:
    return {r["key"]: r for r in rows}


def test_every_protocol_is_published_under_its_version():
    for name, p in PROTOCOLS.items():
        assert PUBLISHED.get((name, p.version)) == p.digest, f"{name}: changed definition, bump its version"


def test_a_changed_definition_changes_the_digest():
    standard = protocol("standard")
    assert dataclasses.replace(standard, episodes=199).digest != standard.digest
    assert dataclasses.replace(standard, conditions=(Condition("x", noise="harsh"),)).digest != standard.digest


def test_spl_targets_are_the_2025_rules():
    spl = protocol("spl-best-kick")
    assert spl.ball_world_xy == (-nao.FIELD_LENGTH / 2 + nao.GOAL_AREA[0], 0.0)
    by_label = {t.label: t for t in spl.targets}
    assert by_label["centre mark"].distance_m == pytest.approx(3.9)
    assert by_label["penalty mark"].distance_m == pytest.approx(7.1)
    assert by_label["corner"].distance_m == pytest.approx(8.92, abs=0.005)
    assert by_label["corner"].direction_deg == pytest.approx(19.7, abs=0.05)
    assert spl.attempts == 3 and len(leaderboard.jobs(spl, ["a"])) == 9


def _attempt(target: str, travel: float, offset: float, contacts: int = 1, direction: float = 0.0) -> dict:
    return {"entry": "e", "target": target, "ball_travel_m": travel, "direction_offset_deg": offset,
            "target_direction_deg": direction, "ball_contacts": contacts}


def test_spl_scoring_best_attempt_void_touches_and_the_field_line():
    spl = protocol("spl-best-kick")
    x0 = spl.ball_world_xy[0]
    half_length, half_width = nao.FIELD_LENGTH / 2, nao.FIELD_WIDTH / 2
    assert attempt_score(_attempt("centre mark", 3.5, 0.0), spl) == pytest.approx(0.4)
    assert attempt_score(_attempt("centre mark", 3.9, 0.0, contacts=2), spl) == pytest.approx(3.9)  # void
    # straight past the far line: scored where it crossed it (x = 4.5), 1.3 m beyond the penalty mark at 3.2
    assert rest_point(_attempt("penalty mark", 12.0, 0.0), spl) == pytest.approx((nao.FIELD_LENGTH / 2, 0.0))
    assert attempt_score(_attempt("penalty mark", 12.0, 0.0), spl) == pytest.approx(nao.PENALTY_MARK_DISTANCE)
    # 45° to the left from (−3.9, 0): the side line y = 3 is crossed at x = −0.9
    assert rest_point(_attempt("corner", 10.0, 45.0 - 19.654, direction=19.654), spl) == pytest.approx(
        (x0 + half_width, half_width))
    assert rest_point(_attempt("corner", 20.0, 180.0), spl) == pytest.approx((-half_length, 0.0))  # backwards
    for undefined in (math.nan, None):  # NaN in memory, None in JSON: the ball did not move
        assert rest_point(_attempt("centre mark", undefined, undefined), spl) == (x0, 0.0)
    with pytest.raises(ValueError, match="no target"):
        attempt_score(_attempt("moon", 1.0, 0.0), spl)
    rows = [_attempt("centre mark", 3.0, 0.0), _attempt("centre mark", 3.8, 0.0), _attempt("penalty mark", 7.0, 0.0)]
    scores = spl_scores(rows, spl)["e"]
    assert scores["targets"]["centre mark"] == pytest.approx(0.1)
    assert scores["score_cm"] is None  # the corner was never attempted: no total, never a better one
    rows.append(_attempt("corner", 8.92, 0.0, direction=19.654))
    assert spl_scores(rows, spl)["e"]["score_cm"] == pytest.approx(100 * (0.1 + 0.1 + 0.0), abs=0.1)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference")
    return out, leaderboard.run(TINY, [ENTRY], out, progress=False)


def test_an_interrupted_run_resumes_to_the_uninterrupted_result(reference, tmp_path, monkeypatch):
    _, ref_rows = reference
    marker = tmp_path / "marker"
    monkeypatch.setenv(MARKER_ENV, str(marker))
    out = tmp_path / "run"
    marker.write_text("2 kill")  # two episodes finish, then a worker dies mid-episode
    with pytest.raises(RuntimeError, match="worker process died"):
        leaderboard.run(TINY, [ENTRY], out, workers=2, progress=False)
    after_kill = leaderboard.load_rows(out)
    assert 1 <= len(after_kill) < TINY.episodes
    marker.write_text("1 ctrl-c")  # one more episode, then Ctrl-C
    with pytest.raises(KeyboardInterrupt):
        leaderboard.run(TINY, [ENTRY], out, workers=1, progress=False)
    assert len(leaderboard.load_rows(out)) == len(after_kill) + 1
    (out / leaderboard.RESULTS_FILE).open("a").write('{"key": "cut sh')  # a line the killed process left half
    rows = leaderboard.run(TINY, [ENTRY], out, workers=2, progress=False)
    assert len(rows) == len({r["key"] for r in rows}) == TINY.episodes  # none lost, none twice
    assert _by_key(rows) == _by_key(ref_rows)


def test_a_folder_of_another_definition_or_other_code_is_refused(reference, tmp_path):
    out, _ = reference
    with pytest.raises(ValueError, match="another definition"):
        leaderboard.run(dataclasses.replace(TINY, seed=7), [ENTRY], out, progress=False)
    shutil.copytree(out, tmp_path / "copy")
    header_path = tmp_path / "copy" / leaderboard.HEADER_FILE
    header = json.loads(header_path.read_text())
    header["provenance"]["commit"] = "0" * 40
    header_path.write_text(json.dumps(header))
    with pytest.raises(ValueError, match="other code or data"):
        leaderboard.run(TINY, [ENTRY], tmp_path / "copy", progress=False)


def test_one_runner_per_folder_and_entries_once(reference):
    out, ref_rows = reference
    with open(out / leaderboard.LOCK_FILE, "w") as lock:
        fcntl.flock(lock.fileno(), fcntl.LOCK_EX)
        with pytest.raises(ValueError, match="another leaderboard run"):
            leaderboard.run(TINY, [ENTRY], out, progress=False)
    rows = leaderboard.run(TINY, [ENTRY, f" {ENTRY} "], out, progress=False)  # the same entry twice: once
    assert len(rows) == len(ref_rows) == TINY.episodes


def test_bad_entries_and_executors_fail_before_running(tmp_path):
    with pytest.raises(ValueError, match="unknown entry"):
        leaderboard.run(TINY, ["no-such-controller"], tmp_path, progress=False)
    with pytest.raises(ValueError, match="cannot load"):
        leaderboard.run(TINY, ["no_such_module:factory"], tmp_path, progress=False)
    with pytest.raises(ValueError, match="executor"):
        leaderboard.run(TINY, ["stand"], tmp_path, executor="slurm", progress=False)
    assert not (tmp_path / leaderboard.RESULTS_FILE).exists()


def test_reports_say_how_they_were_made(reference):
    out, _ = reference
    written = write_reports(out, "nao-kick leaderboard --protocol tiny")
    names = {p.name for p in written}
    assert {"leaderboard.md", "leaderboard.csv", "leaderboard.json", "direction_error.png",
            "success_vs_offset.png"} <= names
    md = (out / "leaderboard.md").read_text()
    assert TINY.digest[:12] in md and ENTRY in md and "complete" in md and f"| {TINY.episodes} |" in md
    assert TINY.digest in (out / "leaderboard.csv").read_text().splitlines()[1]


def test_an_spl_run_reports_its_score_and_field(tmp_path):
    spl = dataclasses.replace(protocol("spl-best-kick"), conditions=TINY.conditions, attempts=1,
                              targets=protocol("spl-best-kick").targets[:1])
    rows = leaderboard.run(spl, ["keyframe"], tmp_path, progress=False)
    assert rows[0]["target"] == "centre mark" and rows[0]["ball_touched"]
    header = json.loads((tmp_path / leaderboard.HEADER_FILE).read_text())
    header["provenance"] = {"commit": None, "dirty": None}  # a run outside a git checkout
    (tmp_path / leaderboard.HEADER_FILE).write_text(json.dumps(header))
    names = {p.name for p in write_reports(tmp_path, "nao-kick leaderboard --protocol spl-best-kick")}
    assert {"spl_field.png", "leaderboard.md"} <= names
    score = json.loads((tmp_path / "leaderboard.json").read_text())["spl_best_kick"]["keyframe"]["score_cm"]
    assert score == pytest.approx(100 * attempt_score(rows[0], spl))
    assert "commit ?" in (tmp_path / "leaderboard.md").read_text()


def test_ray_gives_the_local_numbers(tmp_path):
    ray = pytest.importorskip("ray")
    proto = dataclasses.replace(TINY, episodes=3, conditions=(Condition("rendered vision", randomize=1.0),))
    local = leaderboard.run(proto, ["keyframe"], tmp_path / "local", progress=False)
    try:
        remote = leaderboard.run(proto, ["keyframe"], tmp_path / "ray", workers=2, executor="ray", progress=False)
    finally:
        ray.shutdown()
    assert any(r["ball_contacts"] for r in local)  # the kick touched the ball: a comparison through contact
    assert _by_key(remote) == _by_key(local)


def test_video_replays_the_recorded_run_frame_by_frame(tmp_path):
    """``--video``: the first run of each entry, replayed from its seed with the camera on, equals its recorded
    row; the MP4 has a frame every ``FRAME_EVERY`` cycles and shows the robot moving."""
    imageio = pytest.importorskip("imageio.v2")
    pytest.importorskip("imageio_ffmpeg")
    from nao_kick.eval.leaderboard_video import FRAME_EVERY, INDEX_FILE, SIZE, VIDEO_DIR, write_videos

    proto = dataclasses.replace(TINY, episodes=2)
    rows = leaderboard.run(proto, ["keyframe"], tmp_path, progress=False)
    paths = write_videos(tmp_path, proto, ["keyframe"], progress=False)
    assert [p.name for p in paths] == ["keyframe.mp4", INDEX_FILE]  # one video: the entry's first run
    index = json.loads((tmp_path / VIDEO_DIR / INDEX_FILE).read_text())["keyframe.mp4"]
    first = _by_key(rows)[index["key"]]
    assert first["seed"] == proto.seed and index["matches_recorded_run"] is True
    frames = imageio.mimread(paths[0], memtest=False)
    assert len(frames) == first["steps"] // FRAME_EVERY + 1 and frames[0].shape == (SIZE[1], SIZE[0], 3)
    assert np.abs(frames[0].astype(int) - frames[len(frames) // 3].astype(int)).mean() > 1.0  # the kick moves


def test_report_only_writes_the_reports_of_a_folder_and_runs_nothing(reference, tmp_path, capsys):
    from nao_kick.cli import main

    out = tmp_path / "copy"
    shutil.copytree(reference[0], out)
    before = (out / leaderboard.RESULTS_FILE).read_bytes()
    assert main(["leaderboard", "--protocol", "tiny", "--out", str(out), "--report-only", "--quiet"]) == 0
    assert (out / "leaderboard.md").exists() and (out / leaderboard.RESULTS_FILE).read_bytes() == before
    assert f"{TINY.episodes} runs" in capsys.readouterr().out
    assert main(["leaderboard", "--protocol", "standard", "--out", str(out), "--report-only"]) == 2
    assert "not 'standard'" in capsys.readouterr().err
    assert main(["leaderboard", "--protocol", "tiny", "--out", str(tmp_path / "none"), "--report-only"]) == 2
