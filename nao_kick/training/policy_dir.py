"""A policy folder: what ``nao-kick eval --policy DIR`` and ``nao-kick leaderboard --policy DIR`` run.

``DIR/policy.json`` (``POLICY_FILE``) says what the folder holds: the format and its version, the policy's name,
the SB3 algorithm, the ``ResidualConfig`` (base WBOSC, scale, history), the timing it was trained at, the base
WBOSC's fingerprint (``wbosc_kick.base_fingerprint``: its configuration, interface, servo identification and kick
calibrations; a policy whose base changed since is refused) and the observation size; ``DIR/model.zip`` is the
SB3 model; ``DIR/normalization.npz`` the observation statistics of VecNormalize (mean, var, epsilon, clip) when it
was used — plain arrays, so a robot can apply them without SB3.
``sha256(DIR)`` hashes the three files (evaluation records and leaderboard runs carry it).
"""

from __future__ import annotations

import functools
import hashlib
import json
from dataclasses import asdict
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from nao_kick.controllers.planning import Planner
from nao_kick.controllers.residual import ResidualConfig, ResidualKick
from nao_kick.controllers.wbosc_kick import base_fingerprint, check_base
from nao_kick.robot.spec import RobotSpec

POLICY_FILE = "policy.json"
MODEL_FILE = "model.zip"
NORMALIZATION_FILE = "normalization.npz"
POLICIES_DIR = Path(str(resources.files("nao_kick.models") / "policies"))  # the released policies' folders
RELEASED_POLICIES = {"v5": "wbosc-residual-v1", "v6": "wbosc-residual-v1-v6"}  # per timing preset, in POLICIES_DIR
FORMAT = "nao-kick-policy"
FORMAT_VERSION = 2  # 2: the card records the base WBOSC's fingerprint ("base")
ALGOS = ("PPO", "SAC")


def save_policy(out_dir: Path | str, model: Any, name: str, residual: ResidualConfig, timing: str,
                normalization: Any | None = None, info: dict | None = None, base: dict | None = None) -> Path:
    """Write a policy folder from an SB3 ``model`` (and its ``VecNormalize``); returns the folder. ``base``: the
    fingerprint of the base WBOSC it was trained on (``base_fingerprint``; None: the one this code builds)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    algo = type(model).__name__
    if algo not in ALGOS:
        raise ValueError(f"the model must be one of {ALGOS}, got {algo}")
    model.save(out / MODEL_FILE)
    if normalization is not None:
        rms = normalization.obs_rms
        np.savez(out / NORMALIZATION_FILE, mean=rms.mean, var=rms.var, epsilon=normalization.epsilon,
                 clip=normalization.clip_obs)
    card = {"format": FORMAT, "format_version": FORMAT_VERSION, "name": name, "algo": algo,
            "residual": asdict(residual), "timing": timing,
            "base": base if base is not None else base_fingerprint(residual.wbosc_config(), timing),
            "observation_size": int(model.observation_space.shape[0]), "normalization": normalization is not None,
            "info": info or {}}
    (out / POLICY_FILE).write_text(json.dumps(card, indent=2) + "\n")
    return out


def save_untrained(out_dir: Path | str, timing: str = "v6", residual: ResidualConfig | None = None) -> Path:
    """A policy folder of an untrained residual (PPO, zero output: the WBOSC alone) at ``timing``: what the
    deployment path is built and tested with until a trained policy is released."""
    import gymnasium as gym
    import stable_baselines3
    from stable_baselines3.common.vec_env import DummyVecEnv

    import nao_kick.env  # noqa: F401  (registers the envs)
    from nao_kick.training.residual_init import zero_residual

    residual = residual or ResidualConfig()
    venv = DummyVecEnv([lambda: gym.make("NaoKickResidual-v1", residual=residual, timing=timing, ball_obs="oracle",
                                         randomize=False)])
    model = zero_residual(stable_baselines3.PPO("MlpPolicy", venv, seed=0, device="cpu"))
    out = save_policy(out_dir, model, f"untrained-{timing}", residual, timing, info={"untrained": True})
    venv.close()
    return out


def released_policy_dir(timing: str) -> Path:
    """The released residual policy folder of the timing preset ``timing`` (``RELEASED_POLICIES``); ``ValueError``
    saying what is missing otherwise."""
    if timing not in RELEASED_POLICIES:
        raise ValueError(f"no released policy for timing {timing!r}; timings with one: {sorted(RELEASED_POLICIES)}")
    path = POLICIES_DIR / RELEASED_POLICIES[timing]
    if not (path / POLICY_FILE).is_file():
        raise ValueError(f"the residual policy of timing {timing!r} is not released ({path} holds no {POLICY_FILE}); "
                         f"train one (nao-kick train) and run it with --policy RUN/policy")
    return path


def read_card(policy_dir: Path | str) -> dict:
    """``policy.json`` of a folder, checked; ``ValueError`` saying what is wrong otherwise."""
    path = Path(policy_dir) / POLICY_FILE
    if not path.is_file():
        raise ValueError(f"{policy_dir} is not a policy folder: no {POLICY_FILE}")
    card = json.loads(path.read_text())
    if card.get("format") != FORMAT or card.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{path}: format {card.get('format')!r} version {card.get('format_version')!r}; this code "
                         f"reads {FORMAT!r} version {FORMAT_VERSION}")
    if card.get("algo") not in ALGOS:
        raise ValueError(f"{path}: algo must be one of {ALGOS}, got {card.get('algo')!r}")
    if not isinstance(card.get("base"), dict):
        raise ValueError(f"{path}: no base WBOSC fingerprint (\"base\")")
    if not (Path(policy_dir) / MODEL_FILE).is_file():
        raise ValueError(f"{policy_dir}: no {MODEL_FILE}")
    return card


def sha256(policy_dir: Path | str) -> str:
    """SHA-256 over the folder's policy files (name and content, in a fixed order)."""
    h = hashlib.sha256()
    for name in (POLICY_FILE, MODEL_FILE, NORMALIZATION_FILE):
        path = Path(policy_dir) / name
        if path.exists():
            h.update(name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


class LoadedPolicy:
    """A policy folder's deterministic policy: residual observation → residual action, both float32."""

    def __init__(self, policy_dir: Path | str) -> None:
        import stable_baselines3

        self.card = read_card(policy_dir)
        self.residual = ResidualConfig(**self.card["residual"])
        self.model = getattr(stable_baselines3, self.card["algo"]).load(Path(policy_dir) / MODEL_FILE, device="cpu")
        self._norm = None
        if self.card["normalization"]:
            with np.load(Path(policy_dir) / NORMALIZATION_FILE) as z:
                self._norm = (z["mean"], np.sqrt(z["var"] + float(z["epsilon"])), float(z["clip"]))

    def __call__(self, z: np.ndarray) -> np.ndarray:
        if self._norm is not None:
            mean, std, clip = self._norm
            z = np.clip((z - mean) / std, -clip, clip).astype(np.float32)
        action, _ = self.model.predict(z, deterministic=True)
        return np.asarray(action, dtype=np.float64)


@functools.lru_cache(maxsize=8)
def load_policy(policy_dir: str) -> LoadedPolicy:
    """A folder's policy, loaded once per process."""
    return LoadedPolicy(policy_dir)


def policy_controller(policy_dir: Path | str, spec: RobotSpec, planner: Planner | None = None) -> ResidualKick:
    """The controller of a policy folder for the robot ``spec``: the WBOSC (its plan search on ``planner``, None:
    inline) plus the folder's residual."""
    policy = load_policy(str(Path(policy_dir).resolve()))
    if spec.timing != policy.card["timing"]:  # (its base differs too: say the cause)
        raise ValueError(f"{policy_dir} was trained at timing {policy.card['timing']!r}, the env runs "
                         f"{spec.timing!r}")
    check_base(policy.card["base"], base_fingerprint(policy.residual.wbosc_config(), spec.timing), str(policy_dir),
               "retrain it, or run the code it was trained with")
    kick = ResidualKick(spec, policy.residual, policy, planner)
    if kick.observation_size != policy.card["observation_size"]:
        raise ValueError(f"{policy_dir}: the policy takes {policy.card['observation_size']} observations, this "
                         f"robot spec gives {kick.observation_size} (another env layout or history)")
    return kick
