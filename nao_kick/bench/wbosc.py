"""``nao-kick bench wbosc``: cost of one WBOSC control step in single support, the Pinocchio floor of the
same run, and env steps/s with the WBOSC in the loop.

The WBOSC step is the controller's whole ``act``: state estimation, dynamics update, kick plan, balance +
kick-foot + posture tasks, the prioritized solve and the τ → q_des interface. ``solve_us_median`` replays,
right after each step, its dynamics update and prioritized solve alone (the same state and tasks: the compiled
cycle's ``replay``, the Python backend's ``last_problem``), so the step's remainder is the per-cycle work
around them (estimation, references, balance law, gaze, interface, action); ``solve_us_warm`` times the
same back to back at one mid-swing state, caches warm (what a tight-loop solver benchmark such as TSID's
measures). The dynamics floor is the Pinocchio calls alone (all
terms, Cholesky, M⁻¹, centroidal momentum rate) at the same states. The plan search (``reset``: standing
candidates, then a support step) is timed over the standard scenario's first episodes: it runs again inside
``act`` when the ball estimate moves before lift-off.

Both backends (``WboscConfig.backend``) run side by side in one run, the compiled core where it is built: the
headline figures are the default backend's (``auto``), ``by_backend`` has each and ``speedup_vs_python`` their
step-median ratio; ``<backend>-cop-free`` is the default backend again with the support CoP left free
(``WboscConfig.support_cop_margin=None``): the bound's cost, in the same run.
"""

from __future__ import annotations

import functools
import time
import timeit

import numpy as np
import pinocchio as pin

from nao_kick.controllers import compiled, wbosc
from nao_kick.controllers.wbosc_kick import WboscConfig, WboscKickController
from nao_kick.env.kick_env import NaoKickEnv
from nao_kick.env.scenario import KickTask

WARM_AT_STEP = 60  # the single-support step (mid-swing) whose update + solve is also timed warm, back to back


def run(episodes: int = 3, balance: str = "cmm", interface: str = "blackbox") -> dict:
    backends = ("python", "compiled") if compiled.available() else ("python",)
    by_backend = {b: _measure(b, episodes, balance, interface) for b in backends}
    default = "compiled" if compiled.available() else "python"
    by_backend[f"{default}-cop-free"] = _measure(default, episodes, balance, interface, support_cop_margin=None)
    speedup = by_backend["python"]["wbosc_step_us_median"] / by_backend[default]["wbosc_step_us_median"]
    return {"benchmark": "wbosc", "balance": balance, "interface": interface, "episodes": episodes,
            "backend": default, **by_backend[default], "speedup_vs_python": speedup, "by_backend": by_backend}


def _update_and_solve(ctrl: WboscKickController) -> None:
    """The controller's last dynamics update and prioritized solve again, on its backend (no state changes)."""
    if ctrl.cycle is not None:
        ctrl.cycle.replay()
    else:
        q, v, contacts, tasks, contact_acceleration, cop_box = ctrl.last_problem
        ctrl.dyn.update(q, v)
        wbosc.solve(ctrl.dyn, contacts, tasks, contact_acceleration, cop_box)


def _last_state(ctrl: WboscKickController) -> tuple[np.ndarray, np.ndarray]:
    """The (q, v) of the controller's last solve."""
    return ctrl.cycle.last_state if ctrl.cycle is not None else ctrl.last_problem[:2]


def _measure(backend: str, episodes: int, balance: str, interface: str, **config) -> dict:
    env = NaoKickEnv(noise="nominal", ball_obs="oracle", randomize=False, max_episode_s=3.0)
    ctrl = WboscKickController(env.robot_spec, WboscConfig(balance=balance, interface=interface, backend=backend,
                                                           **config))
    step_us, solve_us, floor_us = [], [], []
    warm_us: float | None = None  # None if an episode set has fewer single-support steps
    steps, loop_time = 0, 0.0
    dyn = ctrl.dyn
    zero = np.zeros(dyn.nv)
    for ep in range(episodes):
        obs, _ = env.reset(seed=ep, options={"task": KickTask("right", np.array((0.27, -0.055)), 0.0, 1.0)})
        ctrl.reset(obs)
        while True:
            t0 = time.perf_counter()
            action = ctrl.act(obs)
            t1 = time.perf_counter()
            obs, _, terminated, truncated, _ = env.step(action)
            t2 = time.perf_counter()
            steps += 1
            loop_time += t2 - t0
            if ctrl.plan.single_support(env.sim.time - env.dt):
                step_us.append((t1 - t0) * 1e6)
                s0 = time.perf_counter()
                _update_and_solve(ctrl)
                solve_us.append((time.perf_counter() - s0) * 1e6)
                q, v = _last_state(ctrl)
                if len(step_us) == WARM_AT_STEP:
                    replay = functools.partial(_update_and_solve, ctrl)
                    warm_us = min(timeit.repeat(replay, number=50, repeat=5)) / 50 * 1e6
                f0 = time.perf_counter()
                pin.computeAllTerms(dyn.model, dyn.data, q, v)
                pin.cholesky.decompose(dyn.model, dyn.data)
                pin.cholesky.computeMinv(dyn.model, dyn.data)
                pin.computeCentroidalMomentumTimeVariation(dyn.model, dyn.data, q, v, zero)
                pin.updateFramePlacements(dyn.model, dyn.data)
                floor_us.append((time.perf_counter() - f0) * 1e6)
            if terminated or truncated:
                break
    plan_ms = []
    for seed in range(1, 21):  # the plan search over the standard scenario
        obs, _info = env.reset(seed=seed)
        t0 = time.perf_counter()
        ctrl.reset(obs)
        plan_ms.append((time.perf_counter() - t0) * 1e3)
    env.close()
    return {"single_support_steps": len(step_us),
            "wbosc_step_us_median": float(np.median(step_us)), "wbosc_step_us_p99": float(np.percentile(step_us, 99)),
            "solve_us_median": float(np.median(solve_us)), "solve_us_warm": warm_us,
            "dynamics_floor_us": float(np.median(floor_us)), "env_steps_per_s_with_wbosc": steps / loop_time,
            "plan_search_ms_median": float(np.median(plan_ms)), "plan_search_ms_max": float(np.max(plan_ms))}
