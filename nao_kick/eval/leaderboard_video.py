"""``nao-kick leaderboard --video``: a kick video per entry — the first run of each entry × condition (× target) of
a leaderboard folder, replayed from its seed with the env's camera on, as MP4 (imageio + imageio-ffmpeg, the
``sim`` extra) in ``DIR/videos/``.

A replay is the very episode the results hold (seeded, deterministic; rendering changes nothing of it):
``videos/index.json`` lists each video with its run's key and whether the replay's row equals the recorded one.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from nao_kick.eval.leaderboard import Job, jobs, load_rows, make_env, play_job
from nao_kick.eval.protocols import Protocol
from nao_kick.jsonio import strict_json, write_json_atomic

VIDEO_DIR = "videos"
INDEX_FILE = "index.json"
FRAME_EVERY = 2  # control cycles per frame: 50 frames/s at 100 Hz, real time
SIZE = (512, 384)  # [px] width, height (4:3, multiples of 16: the encoder does not resize)


def first_jobs(proto: Protocol, entries: list[str]) -> list[Job]:
    """The first job of every entry × condition (× target): the runs that are filmed."""
    seen, out = set(), []
    for job in jobs(proto, entries):
        group = (job.entry, job.condition, job.target)
        if group not in seen:
            seen.add(group)
            out.append(job)
    return out


def video_name(proto: Protocol, job: Job) -> str:
    """A file name for a job's video: entry, condition and target, made safe for file systems."""
    parts = [job.entry]
    if len(proto.conditions) > 1:
        parts.append(proto.conditions[job.condition].label)
    if job.target is not None:
        parts.append(proto.targets[job.target].label)
    return re.sub(r"[^A-Za-z0-9._-]+", "_", "-".join(parts)).strip("_") + ".mp4"


def film(proto: Protocol, job: Job, path: Path) -> dict:
    """Replay ``job`` with the camera on into the MP4 ``path``; the replay's row."""
    try:
        import imageio.v2 as imageio
    except ImportError as error:
        raise RuntimeError("--video needs imageio and imageio-ffmpeg: pip install 'nao-kick[sim]'") from error
    env = make_env(proto.conditions[job.condition], render_mode="rgb_array", render_width=SIZE[0],
                   render_height=SIZE[1])
    fps = env.timing.control_hz / FRAME_EVERY
    try:
        with imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=16) as writer:
            def frame(step: int) -> None:
                if step % FRAME_EVERY == 0:
                    writer.append_data(np.ascontiguousarray(env.render()))

            return play_job(proto, job, env, on_step=frame)
    finally:
        env.close()


def _same(a: dict, b: dict) -> bool:
    """Rows equal, NaN equal to NaN (JSON keeps it as None)."""
    def norm(v):
        return None if isinstance(v, float) and math.isnan(v) else v
    return all(norm(a[k]) == norm(b.get(k)) for k in a)


def write_videos(out_dir: Path, proto: Protocol, entries: list[str], progress: bool = True) -> list[Path]:
    """Film the first run of every entry × condition (× target) of ``out_dir``; the videos and their index."""
    out_dir = Path(out_dir)
    video_dir = out_dir / VIDEO_DIR
    video_dir.mkdir(parents=True, exist_ok=True)
    index_path = video_dir / INDEX_FILE
    index = json.loads(index_path.read_text()) if index_path.exists() else {}
    recorded = {r["key"]: r for r in load_rows(out_dir)}
    written = []
    for job in first_jobs(proto, entries):
        name = video_name(proto, job)
        if progress:
            print(f"filming {job.entry} (seed {job.seed}) → {video_dir / name}", flush=True)
        row = strict_json(film(proto, job, video_dir / name))
        same = _same(row, recorded[job.key]) if job.key in recorded else None
        if same is False:
            print(f"warning: the replay of {job.key} differs from its recorded run", flush=True)
        index[name] = {"key": job.key, "seed": job.seed, "matches_recorded_run": same, "is_success": row["is_success"],
                       "fell": row["fell"], "steps": row["steps"]}
        written.append(video_dir / name)
    written.append(write_json_atomic(index_path, index))
    return written
