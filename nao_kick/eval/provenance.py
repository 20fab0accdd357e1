"""What an evaluation record says about where its figures came from: the code's commit, the package versions,
the hashes of the robot model and of the calibration files the controllers load."""

from __future__ import annotations

import hashlib
import platform
import subprocess
from importlib import metadata, resources
from pathlib import Path

import nao_kick
from nao_kick.robot.spec import model_hash

PACKAGES = ("nao-kick", "numpy", "mujoco", "pin", "gymnasium", "opencv-python-headless", "torch",
            "stable-baselines3")
# the shipped data a controller's result depends on (servo gains, kick calibrations, keyframes, vision model)
DATA_FOLDERS = ("wbosc", "keyframes", "vision")


def git_commit() -> dict[str, str | bool | None]:
    """The checkout's commit, whether it has uncommitted changes and their SHA-256 (the diff against the commit
    and the untracked files' names; None where it is not a git checkout)."""
    root = Path(nao_kick.__file__).resolve().parents[1]

    def git(*args: str) -> bytes:
        return subprocess.run(["git", *args], cwd=root, capture_output=True, check=True, timeout=10).stdout

    try:
        commit = git("rev-parse", "HEAD").decode().strip()
        status = git("status", "--porcelain")
        changes = hashlib.sha256(git("diff", "HEAD", "--binary") + status).hexdigest() if status.strip() else None
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None, "changes_sha256": None}
    return {"commit": commit, "dirty": bool(status.strip()), "changes_sha256": changes}


def package_versions() -> dict[str, str | None]:
    versions: dict[str, str | None] = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def data_hashes() -> dict[str, str]:
    """SHA-256 of every shipped calibration/data file (``nao_kick/models/<folder>/…``) and of the robot model."""
    root = Path(str(resources.files("nao_kick.models")))
    hashes = {"robot_model_urdf": model_hash()}
    for folder in DATA_FOLDERS:
        for path in sorted((root / folder).glob("*.json")):
            hashes[f"{folder}/{path.name}"] = hashlib.sha256(path.read_bytes()).hexdigest()
    return hashes


def provenance() -> dict:
    """Commit, versions, data hashes and the machine, for an evaluation record."""
    import os

    return {**git_commit(), "versions": package_versions(), "data_sha256": data_hashes(),
            "machine": {"platform": platform.platform(), "cpus": os.cpu_count()}}
