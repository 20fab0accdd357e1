"""The robot bundle: ONNX and numpy equal the SB3 policy on recorded observations; the contract; a bundle with a
missing or changed file is refused; a policy whose base WBOSC changed is not exported."""

from __future__ import annotations

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

import nao_kick.env  # noqa: F401  (registers the envs)

sb3 = pytest.importorskip("stable_baselines3")
pytest.importorskip("onnx")
pytest.importorskip("onnxruntime")

from nao_kick.controllers.residual import ResidualConfig  # noqa: E402
from nao_kick.controllers.wbosc_kick import WboscConfig, base_fingerprint  # noqa: E402
from nao_kick.deploy.bundle import CONTRACT_FILE, NUMPY_FILE, ONNX_FILE, load_bundle  # noqa: E402
from nao_kick.deploy.export import OPSET, export_bundle  # noqa: E402
from nao_kick.robot.lola import LOLA_JOINTS  # noqa: E402
from nao_kick.training.policy_dir import POLICY_FILE, LoadedPolicy, read_card, save_policy  # noqa: E402

CONDITIONS = {"ball_obs": "oracle", "randomize": True, "noise": "nominal"}
RESIDUAL = ResidualConfig(history=2)


@pytest.fixture(scope="module")
def recorded():
    """≥ 1000 observations of the WBOSC kicking (a zero residual), as the robot meets them, and the VecNormalize
    that gathered their statistics."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("NaoKickResidual-v1", residual=RESIDUAL, **CONDITIONS)]))
    venv.seed(7)
    venv.reset()
    observations = []
    while len(observations) < 1000:
        venv.step(np.zeros((1, 25), np.float32))
        observations.append(venv.get_original_obs()[0].copy())
    yield venv, np.array(observations, np.float32)
    venv.close()


@pytest.fixture(scope="module", params=["PPO", "SAC"])
def exported(request, recorded, tmp_path_factory):
    """A policy whose residuals span [−1, 1] (its output layer scaled up) and its bundle."""
    venv, observations = recorded
    if request.param == "PPO":
        model = sb3.PPO("MlpPolicy", venv, n_steps=64, batch_size=32, seed=0, device="cpu")
        layer, gain = model.policy.action_net, 100.0  # SB3 initialises it at gain 0.01
    else:
        model = sb3.SAC("MlpPolicy", venv, buffer_size=100, seed=0, device="cpu")
        layer, gain = model.actor.mu, 20.0
    with __import__("torch").no_grad():
        layer.weight.mul_(gain)
    root = tmp_path_factory.mktemp(request.param)
    save_policy(root / "policy", model, f"random-{request.param}", RESIDUAL, "v5", venv)
    sb3_actions = model.predict(venv.normalize_obs(observations), deterministic=True)[0]  # SB3 itself
    return root / "policy", export_bundle(root / "policy", root / "bundle"), observations, sb3_actions


def test_onnx_and_numpy_equal_the_sb3_policy_on_recorded_observations(exported):
    policy_dir, bundle_dir, observations, reference = exported
    assert np.abs(LoadedPolicy(policy_dir)(observations) - reference).max() <= 1e-6  # the policy folder
    assert np.abs(reference).max() > 0.9 and np.mean(np.abs(reference) > 0.99) > 0.001  # the clip is exercised
    bundle = load_bundle(bundle_dir)
    onnx_out = bundle.residual("onnx")(observations)
    numpy_residual = bundle.residual("numpy")
    numpy_out = np.array([numpy_residual(z) for z in observations])  # one at a time, as on the robot
    onnx_residual = bundle.residual("onnx")
    onnx_one = np.array([onnx_residual(z) for z in observations])  # one at a time: the buffers bound once
    assert onnx_residual._run.func == onnx_residual.session._sess.run_with_iobinding  # the fast path, not the fallback
    assert onnx_out.dtype == np.float32 and onnx_out.shape == reference.shape
    assert np.abs(onnx_out - reference).max() <= 1e-5
    assert np.abs(onnx_one - reference).max() <= 1e-5
    assert np.abs(numpy_out - reference).max() <= 1e-5


def test_the_bound_run_falls_back_to_the_public_call_where_onnxruntime_hides_its_session():
    from nao_kick.deploy.bundle import bound_run

    calls = []

    class PublicOnly:  # an onnxruntime without the private objects
        def run_with_iobinding(self, binding, options):
            calls.append((binding, options))

    class OtherPrivate(PublicOnly):  # private objects of another shape
        _sess = object()

    binding, options = type("Binding", (), {"_iobinding": object()})(), object()
    for session in (PublicOnly(), OtherPrivate()):
        calls.clear()
        bound_run(session, binding, options)()
        assert calls == [(binding, options)]


def test_the_bundle_is_float32_opset_17_and_its_contract_says_what_to_feed(exported):
    import onnx

    policy_dir, bundle_dir, observations, _ = exported
    graph = onnx.load(str(bundle_dir / ONNX_FILE))
    assert max(o.version for o in graph.opset_import if o.domain in ("", "ai.onnx")) <= OPSET
    assert graph.graph.input[0].type.tensor_type.elem_type == onnx.TensorProto.FLOAT
    contract = json.loads((bundle_dir / CONTRACT_FILE).read_text())
    assert contract["lola_joints"] == list(LOLA_JOINTS) and contract["observation"]["size"] == observations.shape[1]
    assert contract["observation"]["history"] == 2 and contract["timing"]["name"] == "v5"
    assert set(contract["hashes"]) == {"robot_model_urdf", "policy_folder"}
    assert contract["base"] == read_card(policy_dir)["base"] == base_fingerprint(WboscConfig(), "v5")
    assert contract["action"]["residual_scale_rad"] == ResidualConfig().scale_rad


def test_a_bundle_with_a_missing_or_changed_file_is_refused(exported, tmp_path):
    import shutil

    _, bundle_dir, _, _ = exported
    copy = shutil.copytree(bundle_dir, tmp_path / "copy")
    (copy / NUMPY_FILE).unlink()
    with pytest.raises(ValueError, match=f"{NUMPY_FILE} is missing"):
        load_bundle(copy)
    shutil.copy(bundle_dir / NUMPY_FILE, copy / NUMPY_FILE)
    with (copy / ONNX_FILE).open("ab") as f:
        f.write(b"\0")
    with pytest.raises(ValueError, match="does not match"):
        load_bundle(copy)
    (copy / CONTRACT_FILE).unlink()
    with pytest.raises(ValueError, match="not a bundle"):
        load_bundle(copy)


def test_a_policy_trained_on_another_base_is_not_exported(exported, tmp_path):
    policy_dir = shutil.copytree(exported[0], tmp_path / "policy")
    card = read_card(policy_dir)
    card["base"]["config"]["kick_gains"] = [500.0, 40.0]
    (policy_dir / POLICY_FILE).write_text(json.dumps(card))
    with pytest.raises(ValueError, match=r"another base WBOSC.*config.kick_gains: \[500.0, 40.0\] → \[400.0, 40.0\]"):
        export_bundle(policy_dir, tmp_path / "bundle")
    assert not (tmp_path / "bundle").exists()  # refused before anything is written
