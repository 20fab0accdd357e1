"""``nao-kick export --policy DIR --out BUNDLE``: a policy folder as a robot bundle.

The bundle holds
- ``residual.onnx``: one graph from the residual observation to the residual action (float32 in and out) —
  VecNormalize's observation statistics and clipping (in float64, as in training), the actor's deterministic
  path (PPO: the mean; SAC: tanh of the mean), the clip to [−1, 1] — opset ``OPSET`` (``onnx.checker``);
- ``residual.npz``: the same network as plain arrays for ``nao_kick.deploy.bundle.NumpyResidual`` (robots without
  ONNX Runtime);
- ``contract.json``: what the runtime must feed and expects (``nao_kick.deploy.bundle``): the observation layout
  and units, the residual frame (history, plan features), LoLA's joint order, the timing (rate, delays), the
  residual configuration, the base WBOSC's fingerprint (``wbosc_kick.base_fingerprint``: its configuration, the
  interface's arguments per extra delay, the SHA-256 of the servo identification and the kick calibrations; the
  runtime refuses a bundle whose base its code does not build), and the SHA-256 of every bundle file, the robot
  model and the policy folder, with the versions that exported it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np
import torch
from torch import nn

from nao_kick.controllers.residual import frame_size
from nao_kick.controllers.wbosc_kick import PLAN_FEATURES, base_fingerprint, check_base
from nao_kick.deploy.bundle import (
    CONTRACT_FILE,
    CONTRACT_FORMAT,
    CONTRACT_VERSION,
    NUMPY_FILE,
    ONNX_FILE,
    ONNX_INPUT,
    ONNX_OUTPUT,
)
from nao_kick.eval.provenance import git_commit, package_versions
from nao_kick.robot.lola import LOLA_JOINTS
from nao_kick.robot.timing import timing_preset

OPSET = 17
_ACTIVATIONS = {nn.Tanh: "tanh", nn.ReLU: "relu"}  # what the numpy evaluation implements


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class _Residual(nn.Module):
    """Normalization → actor → output squash/clip, the deterministic policy as one module."""

    def __init__(self, mean: np.ndarray, std: np.ndarray, clip: float, layers: nn.Sequential, tanh: bool) -> None:
        super().__init__()
        # the normalization in float64, as VecNormalize computes it during training; the network in float32
        self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float64))
        self.register_buffer("std", torch.as_tensor(std, dtype=torch.float64))
        self.clip, self.layers, self.tanh = float(clip), layers, tanh

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        x = torch.clamp((z.double() - self.mean) / self.std, -self.clip, self.clip).float()
        a = self.layers(x)
        return torch.tanh(a) if self.tanh else torch.clamp(a, -1.0, 1.0)


def actor_layers(model) -> tuple[nn.Sequential, bool]:
    """The actor's layers from observation features to the action mean, and whether tanh squashes them."""
    name = type(model).__name__
    if name == "PPO":
        policy = model.policy
        return nn.Sequential(*policy.mlp_extractor.policy_net, policy.action_net), False
    if name == "SAC":
        actor = model.actor
        return nn.Sequential(*actor.latent_pi, actor.mu), True
    raise ValueError(f"export knows PPO and SAC policies, got {name}")


def _numpy_layers(layers: nn.Sequential) -> tuple[list[str], dict[str, np.ndarray]]:
    ops, arrays = [], {}
    for module in layers:
        if isinstance(module, nn.Linear):
            arrays[f"w{len(ops)}"] = module.weight.detach().numpy().astype(np.float32)
            arrays[f"b{len(ops)}"] = module.bias.detach().numpy().astype(np.float32)
            ops.append("linear")
        elif type(module) in _ACTIVATIONS:
            ops.append(_ACTIVATIONS[type(module)])
        else:
            raise ValueError(f"the numpy evaluation has no {type(module).__name__} layer")
    return ops, arrays


def export_bundle(policy_dir: Path | str, out_dir: Path | str) -> Path:
    """Write the bundle of a policy folder into ``out_dir``; returns the folder."""
    import onnx

    from nao_kick.env.kick_env import NaoKickEnv
    from nao_kick.training.policy_dir import LoadedPolicy
    from nao_kick.training.policy_dir import sha256 as policy_sha256

    policy = LoadedPolicy(policy_dir)
    card, residual = policy.card, policy.residual
    check_base(card["base"], base_fingerprint(residual.wbosc_config(), card["timing"]), str(policy_dir),
               "retrain it, or export it with the code it was trained with")  # before anything is written
    size = card["observation_size"]
    if policy._norm is not None:
        mean, std, clip = policy._norm
    else:
        mean, std, clip = np.zeros(size), np.ones(size), np.inf
    layers, tanh = actor_layers(policy.model)
    module = _Residual(mean, std, min(clip, 1e30), layers, tanh).eval()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with torch.no_grad():
        torch.onnx.export(module, (torch.zeros(1, size),), str(out / ONNX_FILE), input_names=[ONNX_INPUT],
                          output_names=[ONNX_OUTPUT], opset_version=OPSET, dynamo=False,
                          dynamic_axes={ONNX_INPUT: {0: "batch"}, ONNX_OUTPUT: {0: "batch"}})
    onnx.checker.check_model(onnx.load(str(out / ONNX_FILE)))
    ops, arrays = _numpy_layers(layers)
    np.savez(out / NUMPY_FILE, mean=np.asarray(mean, np.float64), std=np.asarray(std, np.float64),
             clip=np.float64(min(clip, 1e30)), tanh=np.bool_(tanh), ops=np.array(ops), **arrays)

    timing = timing_preset(card["timing"])
    env = NaoKickEnv(timing=card["timing"], ball_obs="oracle", randomize=False)
    spec = env.robot_spec
    env.close()
    contract = {
        "format": CONTRACT_FORMAT, "format_version": CONTRACT_VERSION, "policy": card["name"],
        "observation": {"size": size, "history": residual.history, "frame_size": frame_size(spec),
                        "frame": ["robot observation (env layout)", "WBOSC joint targets [rad] (25, LoLA order)",
                                  "plan features"],
                        "env_layout": {k: list(v) for k, v in spec.observation_layout.items()},
                        "plan_features": list(PLAN_FEATURES),
                        "units": "joint positions [rad], velocities [rad/s] (encoder difference over one cycle), "
                                 "gyroscope [rad/s], accelerometer [m/s², LoLA's sign: −g on z upright], "
                                 "torso angles [rad], FSR [kg], "
                                 "previous action (normalized), ball position [m] and velocity [m/s] (robot frame), "
                                 "ball visible (0/1), command (cos, sin, distance [m]), time since the command [s]"},
        "action": {"size": len(LOLA_JOINTS), "residual_scale_rad": residual.scale_rad,
                   "meaning": "joint targets = clip(WBOSC targets + residual_scale_rad × residual, joint limits)"},
        "robot_spec": spec.to_json(),
        "lola_joints": list(LOLA_JOINTS),
        "timing": dataclasses.asdict(timing),
        "residual": dataclasses.asdict(residual),
        "base": card["base"],
        "hashes": {"robot_model_urdf": spec.model_sha256, "policy_folder": policy_sha256(policy_dir)},
        "files": {name: file_sha256(out / name) for name in (ONNX_FILE, NUMPY_FILE)},
        "exported_by": {**git_commit(), "versions": package_versions()},
    }
    (out / CONTRACT_FILE).write_text(json.dumps(contract, indent=2) + "\n")
    return out
