"""``nao-kick bench runtime``: the onboard runtime's cycle time on this machine — a sensor packet in, a command
packet out (``KickRuntime.cycle``: parse, observation, WBOSC, residual, safety, pack) — over whole kicks served by
the simulation in process (lock-step, as ``nao-kick lola-sim`` serves them, without the socket).

The plan search runs in the runtime's planner process (``controllers/planning.py``); cycles while a search is in
flight (asked for, not yet taken) and each kick's first cycle (which builds the waiting kick's one plan) are also
reported apart, with the searches' own times in the planner process. The residual network alone (ONNX Runtime
and numpy) is timed on the episodes' residual observations. Without ``bundle`` an untrained v6 bundle is exported
to a temporary folder.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import msgpack
import numpy as np

from nao_kick.deploy.lola_sim import sensor_packet
from nao_kick.deploy.runtime import KickRuntime
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.robot.action import targets_to_action


def _percentiles(ms: np.ndarray) -> dict:
    if ms.size == 0:
        return {"n": 0}
    return {"n": int(ms.size), "median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99)),
            "max_ms": float(ms.max())}


def run(bundle: Path | str | None = None, episodes: int = 3, seed: int = 5000) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        if bundle is None:
            from nao_kick.deploy.export import export_bundle
            from nao_kick.training.policy_dir import save_untrained

            bundle = export_bundle(save_untrained(Path(tmp) / "policy", timing="v6"), Path(tmp) / "bundle")
        runtime = KickRuntime(bundle, ramp_s=0.0)
        timing = runtime.bundle.contract["timing"]["name"]
        env = NaoKickEnv(timing=timing, ball_obs="vision_model")
        planning: list[bool] = []  # a search in flight during the cycle
        first: list[bool] = []  # a kick's first cycle
        residual_obs = []
        observe = runtime.kick.observe

        def recording(obs):
            z = observe(obs)
            residual_obs.append(z)
            return z

        runtime.kick.observe = recording
        try:
            for i in range(episodes):
                obs, _ = env.reset(seed=seed + i)
                is_first = True
                while True:
                    in_flight = runtime.planner.pending
                    out = msgpack.unpackb(runtime.cycle(sensor_packet(env, obs, i)))
                    planning.append(in_flight or runtime.planner.pending)
                    first.append(is_first)
                    is_first = False
                    env.set_stiffness(np.array(out["Stiffness"]))
                    obs, _, terminated, truncated, _ = env.step(targets_to_action(np.array(out["Position"])))
                    if terminated or truncated:
                        break
        finally:
            env.close()
            runtime.close()
        ms = np.array(runtime.stats.cycle_s)[-len(planning):] * 1e3
        flags, first = np.array(planning), np.array(first)
        planner = runtime.planner.stats
        z = np.array(residual_obs[:500], np.float32)
        network = {}
        for backend in ("onnx", "numpy"):
            policy = runtime.bundle.residual(backend)
            times = []
            for row in z:
                t0 = time.perf_counter()
                policy(row)
                times.append(time.perf_counter() - t0)
            network[backend] = _percentiles(np.array(times) * 1e3)
    return {"benchmark": "runtime", "timing": timing, "episodes": episodes, "seed": seed,
            "cycle": _percentiles(ms), "cycle_without_plan_search": _percentiles(ms[~flags & ~first]),
            "cycle_while_plan_search_runs": _percentiles(ms[flags & ~first]), "first_cycle_of_a_kick": _percentiles(
                ms[first]), "plan_search_in_planner_process": _percentiles(np.array(planner.search_s) * 1e3),
            "plan_latency_cycles": runtime.planner.latency_cycles, "late_plans": planner.late,
            "budget_ms": runtime.budget_s * 1e3,
            "overruns": runtime.stats.overruns, "residual_network": network,
            "period_ms": runtime.dt * 1e3}
