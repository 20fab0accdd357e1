"""The onboard runtime: robot-side imports only, the same kick over the LoLA socket as in process, safety states,
fuzzed packets never crash it nor send a command outside the limits, a bundle for another robot is refused."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("stable_baselines3")
pytest.importorskip("onnxruntime")

from nao_kick.deploy.lola import SENSOR_KEYS, pack_sensors
from nao_kick.deploy.runtime import FALL_ANGLE, PROTECTIVE_STIFFNESS, KickRuntime, serve
from nao_kick.robot.action import HOME, LOWER, UPPER
from nao_kick.robot.observation import PACKET_SIZE

CONDITIONS = {"timing": "v6", "noise": "none", "ball_obs": "oracle", "randomize": False}


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    from nao_kick.deploy.export import export_bundle
    from nao_kick.training.policy_dir import save_untrained

    root = tmp_path_factory.mktemp("bundle")
    policy = save_untrained(root / "policy", timing="v6")
    return export_bundle(policy, root / "bundle"), policy


def _standing_packet(roll: float = 0.0, chest: bool = False) -> bytes:
    packet = np.zeros(PACKET_SIZE)
    packet[:25] = HOME
    packet[25 + 5] = -9.81  # accelerometer z, LoLA sign
    packet[25 + 6] = roll
    packet[25 + 8:] = 1.3  # FSR [kg]
    return pack_sensors(packet, np.ones(25), chest_button=chest)


def _command(raw: bytes) -> tuple[np.ndarray, np.ndarray]:
    out = msgpack.unpackb(raw)
    return np.array(out["Position"]), np.array(out["Stiffness"])


def test_the_runtime_imports_no_simulator_nor_training_stack():
    code = ("import sys; import nao_kick.deploy.runtime; "
            "bad = [m for m in ('torch', 'mujoco', 'gymnasium', 'cv2', 'stable_baselines3') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr


def test_over_the_lola_socket_the_kick_is_the_in_process_kick(bundle, tmp_path):
    """``nao-kick lola-sim`` in its own process, the runtime here with its plan search in a third: the episodes
    equal the in-process evaluation of the same policy on the same seeds, planning inline with the runtime's plan
    latency (lock-step, and late plans waited for: the same numbers)."""
    from nao_kick.controllers.planning import InlinePlanner
    from nao_kick.deploy.runtime import PLAN_LATENCY_CYCLES
    from nao_kick.env.kick_env import NaoKickEnv
    from nao_kick.eval.runner import play
    from nao_kick.training.policy_dir import policy_controller

    bundle_dir, policy = bundle
    sock, rows_path = str(tmp_path / "lola.sock"), tmp_path / "rows.json"
    server = subprocess.Popen([sys.executable, "-m", "nao_kick.cli", "lola-sim", "--episodes", "2", "--seed", "1000",
                               "--timing", "v6", "--noise", "none", "--ball-obs", "oracle", "--no-randomize",
                               "--socket", sock, "--json", str(rows_path)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    try:
        with KickRuntime(bundle_dir, ramp_s=0.0, plan_wait=True) as runtime:
            stats = serve(runtime, sock, connect_timeout_s=60.0)
        _, err = server.communicate(timeout=120)
    finally:
        server.kill()
    assert server.returncode == 0, err[-2000:]
    over_socket = json.loads(rows_path.read_text())["episodes"]
    env = NaoKickEnv(**CONDITIONS)
    in_process = [play(env, policy_controller(policy, env.robot_spec, InlinePlanner(PLAN_LATENCY_CYCLES)), seed)
                  for seed in (1000, 1001)]
    for a, b in zip(over_socket, in_process, strict=True):
        assert a["steps"] == b["steps"] and a["ball_contacts"] == b["ball_contacts"] >= 1
        assert a["rest_distance_to_target_m"] == pytest.approx(b["rest_distance_to_target_m"], abs=1e-4)
    assert stats.malformed == 0 and stats.rate_clamped == 0 and stats.cycles == sum(r["steps"] for r in over_socket)
    assert runtime.planner.stats.searches >= 2  # the plans came from the planner process


def test_ramp_fall_chest_button_and_a_malformed_packet(bundle):
    with KickRuntime(bundle[0], ramp_s=0.12) as runtime:  # 10 cycles at 12 ms
        stiffness = [_command(runtime.cycle(_standing_packet()))[1][0] for _ in range(5)]
        assert np.allclose(np.diff(stiffness), runtime.dt / 0.12) and runtime.mode == "RAMP"
        held, s = _command(runtime.cycle(b"\xc1 not msgpack"))  # malformed: the measured posture, the same stiffness
        assert runtime.stats.malformed == 1 and np.allclose(held, HOME, atol=1e-6)
        assert s[0] == pytest.approx(stiffness[-1])
        for _ in range(10):
            runtime.cycle(_standing_packet())
        assert runtime.mode == "KICK"
        q, s = _command(runtime.cycle(_standing_packet(roll=FALL_ANGLE + 0.1)))
        assert runtime.mode == "FALLEN" and np.allclose(s, PROTECTIVE_STIFFNESS)
        toward = np.abs(q - runtime.protective) < np.abs(HOME - runtime.protective) - 1e-9  # within the rate clamp
        assert toward[np.abs(HOME - runtime.protective) > 1e-3].all()
        _, s_before = _command(runtime.cycle(_standing_packet(chest=True)))
        assert runtime.mode == "STOP"
        later = [_command(runtime.cycle(_standing_packet(chest=True)))[1][0] for _ in range(12)]
        assert later[0] < s_before[0] and later[-1] == 0.0  # down to off over the ramp


def test_a_bundle_for_another_robot_model_is_refused(bundle, tmp_path):
    copy = shutil.copytree(bundle[0], tmp_path / "other")
    contract = json.loads((copy / "contract.json").read_text())
    contract["robot_spec"]["model_sha256"] = "0" * 64
    (copy / "contract.json").write_text(json.dumps(contract))
    with pytest.raises(ValueError, match="robot model"):
        KickRuntime(copy)


def test_a_bundle_for_another_base_wbosc_is_refused(bundle, tmp_path, monkeypatch):
    import nao_kick.deploy.runtime as runtime_module
    from nao_kick.controllers.wbosc_kick import BLACKBOX_MEASURED_SPEED_SHARE

    copy = shutil.copytree(bundle[0], tmp_path / "other")
    contract = json.loads((copy / "contract.json").read_text())
    contract["base"]["interface"]["drift_correction"] = 1.0  # a base that fed forward the measured speed at v6
    (copy / "contract.json").write_text(json.dumps(contract))
    share = BLACKBOX_MEASURED_SPEED_SHARE["v6"][0]  # (the share without an extra cycle of delay)
    started = []
    monkeypatch.setattr(runtime_module, "ProcessPlanner", lambda *a, **k: started.append(a))
    with pytest.raises(ValueError, match=rf"another base WBOSC.*interface.drift_correction: 1.0 → {share}"):
        KickRuntime(copy)
    assert not started  # refused before its planner process starts
    monkeypatch.undo()
    del contract["base"]
    (copy / "contract.json").write_text(json.dumps(contract))
    with pytest.raises(ValueError, match="no base WBOSC fingerprint"):
        KickRuntime(copy)
    contract["format_version"] = 1  # a bundle exported before the contract held the base
    (copy / "contract.json").write_text(json.dumps(contract))
    with pytest.raises(ValueError, match="version 1; this runtime reads 'nao-kick-bundle' version 2"):
        KickRuntime(copy)


_numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32), st.integers(-10**6, 10**6),
                     st.booleans(), st.text(max_size=3), st.none())
_arrays = st.lists(_numbers, min_size=0, max_size=30)
_keys = st.sampled_from([k for k, _ in SENSOR_KEYS] + ["Touch", "Ball", "KickCommand", "Episode", "Battery", "x"])


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(st.dictionaries(_keys, st.one_of(_arrays, _numbers), max_size=10), st.binary(max_size=64),
                 _arrays, _numbers))
def test_fuzzed_packets_never_crash_the_runtime_nor_leave_the_limits(bundle, data):
    runtime = _fuzz_runtime("r", bundle[0])
    for raw in (_standing_packet(), data, _safe_pack(data)):  # a good packet, the object as decoded, its bytes
        q, s = _command(runtime.cycle(raw))
        assert np.isfinite(q).all() and np.all((q >= LOWER - 1e-6) & (q <= UPPER + 1e-6))
        assert np.all((s >= 0.0) & (s <= 1.0))


def _both_parses(data: dict) -> tuple:
    """The fast path's frame (or None: it declined) and the checked path's (or None: it refused the packet, and then
    the fast path must have declined too)."""
    from nao_kick.deploy.lola import MalformedPacketError, _parse_checked, _parse_plain

    fast = _parse_plain(data)
    try:
        return fast, _parse_checked(data)
    except MalformedPacketError:
        assert fast is None
        return None, None


_LENGTHS = {**dict(SENSOR_KEYS), "Touch": 14, "Ball": 5, "KickCommand": 3, "Episode": 1}
_key_and_value = st.sampled_from(sorted(_LENGTHS)).flatmap(lambda key: st.tuples(st.just(key), st.one_of(
    st.none(), _arrays, _numbers,
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), min_size=_LENGTHS[key], max_size=_LENGTHS[key]),
    st.lists(st.one_of(st.floats(-10, 10, width=32), st.integers(-3, 3), st.booleans()), min_size=_LENGTHS[key],
             max_size=_LENGTHS[key]),
    st.lists(st.integers(), min_size=1, max_size=1))))  # any int, as msgpack may decode an Episode


@settings(max_examples=400, deadline=None)
@given(_key_and_value, st.booleans())
def test_the_fast_packet_parse_gives_the_checked_parse_frame(key_and_value, drop):
    """``parse_sensors`` converts a packet of plain floats at once (``_parse_plain``) and checks anything else key by
    key (``_parse_checked``): on a good packet with one key changed or dropped, the fast path either declines or
    gives the checked path's frame, and declines wherever the checked path refuses the packet."""
    from nao_kick.deploy.lola import _parse_plain

    data = msgpack.unpackb(pack_sensors(np.linspace(-1.0, 1.0, PACKET_SIZE), np.ones(25), chest_button=True,
                                        ball=np.array((0.2, 0.05, 0.0, 0.0, 1.0)), command=np.array((1.0, 0.0, 2.0)),
                                        episode=3))
    assert _parse_plain(data) is not None  # the common packet takes the fast path
    key, value = key_and_value
    if drop:
        data.pop(key)
    else:
        data[key] = value
    fast, checked = _both_parses(data)
    if fast is not None and checked is not None:
        assert np.array_equal(fast.packet, checked.packet) and fast.chest_button == checked.chest_button
        assert fast.episode == checked.episode
        for a, b in ((fast.ball, checked.ball), (fast.command, checked.command)):
            assert (a is None and b is None) or np.array_equal(a, b)


@pytest.mark.parametrize("episode", [3, -7, 2**53, 2**53 + 1, -(2**53) - 1, 2**63, 2**64 - 1, 2**70, -(2**63) - 1])
def test_the_fast_packet_parse_keeps_the_checked_parse_episode(episode):
    """Episode numbers travel through float64 on the checked path: the fast path takes only those it keeps exact."""
    data = msgpack.unpackb(_standing_packet())
    data["Episode"] = [episode]
    fast, checked = _both_parses(data)
    if checked is None:
        return
    assert fast is None or fast.episode == checked.episode
    assert (fast is not None) is (abs(episode) <= 2**53)


@pytest.mark.parametrize("chest", [(0.0, 1.0, 0.0), (1.0, 1.0, 0.0)])
def test_the_command_packet_is_the_msgpack_map(chest):
    """``pack_command`` packs its constant keys once: its bytes are those of its whole map packed at once."""
    from nao_kick.deploy.lola import _COMMAND_TAIL, pack_command

    position, stiffness = np.linspace(-2.0, 2.0, 25), np.linspace(0.0, 1.0, 25)
    whole = {"Position": position.astype(np.float32).tolist(), "Stiffness": stiffness.astype(np.float32).tolist(),
             **_COMMAND_TAIL, "Chest": list(chest)}
    assert pack_command(position, stiffness, chest) == msgpack.packb(whole, use_single_float=True)


_FUZZ_RUNTIME: dict = {}


@pytest.fixture(scope="module", autouse=True)
def _close_fuzz_runtimes():
    """The fuzz tests' runtimes (and their planner processes) end with the module."""
    yield
    for runtime in _FUZZ_RUNTIME.values():
        runtime.close()
    _FUZZ_RUNTIME.clear()


def _fuzz_runtime(name: str, bundle_dir) -> KickRuntime:
    """One runtime per fuzz test, kept across its examples (the state a long run builds up is part of the test)."""
    if name not in _FUZZ_RUNTIME:
        _FUZZ_RUNTIME[name] = KickRuntime(bundle_dir, ramp_s=0.0)
    return _FUZZ_RUNTIME[name]


def _safe_pack(data) -> bytes:
    try:
        return msgpack.packb(data, use_single_float=True)
    except (TypeError, ValueError, OverflowError):
        return b"\x00"


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from([k for k, _ in SENSOR_KEYS]), st.integers(0, 24),
       st.floats(allow_nan=True, allow_infinity=True, width=32))
def test_a_valid_packet_with_one_wild_value_while_kicking(bundle, key, index, value):
    """A packet of the right shape with one value anywhere (NaN, ±inf, huge) in the middle of a kick."""
    runtime = _fuzz_runtime("kick", bundle[0])
    runtime.cycle(_standing_packet())
    good = msgpack.unpackb(_standing_packet())
    good[key][index % len(good[key])] = value
    q, s = _command(runtime.cycle(msgpack.packb(good)))
    assert runtime.mode in ("KICK", "FALLEN")
    assert np.isfinite(q).all() and np.all((q >= LOWER - 1e-6) & (q <= UPPER + 1e-6)) and np.all((s >= 0) & (s <= 1))


def test_while_kicking_a_malformed_packet_holds_the_last_command(bundle):
    with KickRuntime(bundle[0], ramp_s=0.0) as runtime:
        for _ in range(3):
            last, _ = _command(runtime.cycle(_standing_packet()))
        held, s = _command(runtime.cycle(b"\x93 broken"))
        assert runtime.mode == "KICK" and np.allclose(held, last, atol=1e-6) and np.allclose(s, 1.0)


def test_a_residual_that_answers_nan_leaves_the_wbosc_command(bundle, monkeypatch):
    from nao_kick.deploy.bundle import Bundle

    with KickRuntime(bundle[0], ramp_s=0.0) as runtime:  # the untrained residual answers 0: the WBOSC's command
        reference = [runtime.cycle(_standing_packet()) for _ in range(5)]
    monkeypatch.setattr(Bundle, "residual", lambda self, backend="onnx": (lambda z: np.full(25, np.nan, np.float32)))
    with KickRuntime(bundle[0], ramp_s=0.0) as runtime:
        broken = [runtime.cycle(_standing_packet()) for _ in range(5)]
        assert runtime.stats.errors == 0 and runtime.stats.malformed == 0
    assert broken == reference


def test_a_target_jump_is_held_to_the_rate_limit(bundle):
    from nao_kick.deploy.runtime import MAX_TARGET_RATE

    with KickRuntime(bundle[0], ramp_s=0.0) as runtime:
        for _ in range(3):
            last, _ = _command(runtime.cycle(_standing_packet()))
        assert runtime.stats.rate_clamped == 0
        runtime.kick.act = lambda obs: np.ones(25, np.float32)  # every joint asked for its upper limit at once
        q, _ = _command(runtime.cycle(_standing_packet()))
        assert runtime.stats.rate_clamped == 1 and runtime.stats.errors == 0
        step = MAX_TARGET_RATE * runtime.dt
        assert np.all(np.abs(q - last) <= step + 1e-5) and np.any(np.abs(q - last) >= step - 1e-5)


def test_a_bundle_of_another_timing_or_a_network_of_another_shape_is_refused(bundle, monkeypatch):
    with pytest.raises(ValueError, match="'v6' timing, the robot runs 'v5'"):
        KickRuntime(bundle[0], timing="v5")
    from nao_kick.deploy.bundle import Bundle

    monkeypatch.setattr(Bundle, "residual", lambda self, backend="onnx": (lambda z: np.zeros(24, np.float32)))
    with pytest.raises(ValueError, match="answers shape"):
        KickRuntime(bundle[0])


def test_the_ball_and_the_command_come_from_the_perception_socket(bundle, tmp_path):
    """LoLA's packets carry no ball: the robot's perception sends it (and the behaviour the command) as datagrams."""
    import socket
    import time

    from nao_kick.deploy.perception import PerceptionInput, send_perception

    path = str(tmp_path / "perception.sock")
    perception = PerceptionInput(path, max_age_s=0.3)
    with KickRuntime(bundle[0], ramp_s=0.0, perception=perception) as runtime:
        seen = []
        observe = runtime.kick.observe
        runtime.kick.observe = lambda obs: (seen.append(np.array(obs)), observe(obs))[1]
        layout = {k: slice(*v) for k, v in runtime.spec.observation_layout.items()}
        runtime.cycle(_standing_packet())  # nothing sent yet: no ball, the command-line command
        assert seen[-1][layout["ball_visible"]][0] == 0.0
        np.testing.assert_allclose(seen[-1][layout["command"]], runtime.default_command, atol=1e-6)
        send_perception(path, ball=np.array((0.25, 0.05, 0.0, 0.0, 1.0)), command=np.array((0.8, 0.6, 2.5)))
        with socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM) as sock:
            sock.sendto(b"\xc1 not msgpack", path)
        runtime.cycle(_standing_packet())
        obs = seen[-1]
        np.testing.assert_allclose(obs[layout["ball_position"]], (0.25, 0.05), atol=1e-6)
        assert obs[layout["ball_visible"]][0] == 1.0 and perception.received == 1 and perception.malformed == 1
        np.testing.assert_allclose(obs[layout["command"]], (0.8, 0.6, 2.5), atol=1e-6)
        time.sleep(0.35)
        runtime.cycle(_standing_packet())  # the estimate has aged: not seen any more, the command stays
        assert seen[-1][layout["ball_visible"]][0] == 0.0
        np.testing.assert_allclose(seen[-1][layout["command"]], (0.8, 0.6, 2.5), atol=1e-6)
    assert not (tmp_path / "perception.sock").exists()  # closed with the runtime


def test_the_runtime_commands_the_in_simulation_residual_kick(tmp_path):
    """A residual that moves every joint (a random output layer, scaled up): the runtime, fed the recorded sensor
    packets of an in-simulation episode, commands that episode's joint targets to float32 precision, cycle by
    cycle (the plan search in its planner process, the simulation's inline, both with the runtime's latency)."""
    import gymnasium as gym
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv

    from nao_kick.controllers.planning import InlinePlanner
    from nao_kick.controllers.residual import ResidualConfig
    from nao_kick.deploy.export import export_bundle
    from nao_kick.deploy.lola_sim import sensor_packet
    from nao_kick.deploy.runtime import PLAN_LATENCY_CYCLES
    from nao_kick.env.kick_env import NaoKickEnv
    from nao_kick.robot.action import action_to_targets
    from nao_kick.training.policy_dir import policy_controller, save_policy

    residual = ResidualConfig()
    venv = DummyVecEnv([lambda: gym.make("NaoKickResidual-v1", residual=residual, **CONDITIONS)])
    model = sb3.PPO("MlpPolicy", venv, seed=1, device="cpu")
    with torch.no_grad():
        model.policy.action_net.weight.mul_(40.0)  # residuals of tenths of their range
    policy = save_policy(tmp_path / "policy", model, "random-v6", residual, "v6")
    venv.close()
    bundle = export_bundle(policy, tmp_path / "bundle")
    env = NaoKickEnv(**CONDITIONS)
    controller = policy_controller(policy, env.robot_spec, InlinePlanner(PLAN_LATENCY_CYCLES))
    obs, _ = env.reset(seed=1002)
    controller.reset(obs)
    packets, targets, base = [], [], []
    for _ in range(250):  # through the weight shift, the lift and the swing
        packets.append(sensor_packet(env, obs, 0))
        action = controller.act(obs)
        targets.append(action_to_targets(action.astype(np.float64)))
        base.append(controller.base_targets)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    residuals = np.abs(np.array(targets) - np.array(base))  # [rad] what the residual added to the WBOSC's
    with KickRuntime(bundle, ramp_s=0.0, plan_wait=True) as runtime:
        commands = np.array([_command(runtime.cycle(p))[0] for p in packets])
        assert runtime.planner.stats.searches >= 1 and runtime.stats.rate_clamped == 0
    assert np.abs(commands - np.array(targets)).max() <= 1e-6
    assert np.median(residuals) > 0.005 and residuals.max() > 0.03  # it moved the joints: not the WBOSC alone
