"""Domain randomization, a switch separate from sensor noise: drawn once per episode at reset (NaoKick-v1's
default: the simulated robot is never the controllers' model).

Every draw starts from the nominal model, so episodes never accumulate changes. The ranges and why (a fleet of
NAOs differs at least this much; none is narrower than the first release's):

- link masses ×0.9…1.1 per link (inertias scale with them): Aldebaran's masses are CAD values; robots carry
  different batteries, covers, cables and screws, and wear; SPL teams re-weigh and re-calibrate per robot;
- link CoMs ±5 mm per link and axis: CAD CoMs of parts whose masses differ by 10 % shift by millimetres;
- sliding friction of floor, feet and ball ×0.7…1.3: SPL carpets differ between venues and wear, soles age;
- servo position gain and damping ×0.8…1.2 per servo: the DCM's gains are not public (FACTS §6), and motors,
  gearboxes and their temperature differ per joint;
- command latency +0…1 control cycle: DCM/LoLA timing jitter and a loaded CPU (the V6's 36 ms round trip is
  a measured typical value, not a constant);
- ball mass 40…48 g: the SPL ball's tolerance;
- light ×0.75…1.25, carpet tint ±0.08, ball white ×0.85…1: venue lighting and ball batches (vision only).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np

from nao_kick.env import mjcf
from nao_kick.env.sim.simulator import NaoSim


@dataclass(frozen=True)
class DomainRandomization:
    """Uniform ranges (low, high) of the randomized quantities."""

    link_mass_scale: tuple[float, float] = (0.9, 1.1)  # per robot link
    com_offset_m: float = 0.005  # per link and axis, ± [m]
    friction_scale: tuple[float, float] = (0.7, 1.3)  # sliding friction of floor, feet and ball
    kp_scale: tuple[float, float] = (0.8, 1.2)  # per servo, position gain
    kd_scale: tuple[float, float] = (0.8, 1.2)  # per servo, damping gain
    extra_command_delay: tuple[int, int] = (0, 1)  # [control cycles], inclusive
    ball_mass_kg: tuple[float, float] = (0.040, 0.048)
    light_scale: tuple[float, float] = (0.75, 1.25)  # diffuse and ambient light
    carpet_tint: float = 0.08  # ± per RGB channel of the carpet colour
    ball_tint: tuple[float, float] = (0.85, 1.0)  # the ball's white, per channel

    def scaled(self, k: float) -> DomainRandomization:
        """The robot's mismatch ranges (masses, CoMs, friction, servo gains, latency) ×``k`` about nominal (scale
        ranges about 1, offsets about 0, the latency's upper bound rounded); the ball and the light unchanged."""
        if k < 0:
            raise ValueError(f"the randomization scale must be ≥ 0, got {k}")

        def about_one(r: tuple[float, float]) -> tuple[float, float]:
            return (max(0.0, 1.0 - k * (1.0 - r[0])), 1.0 + k * (r[1] - 1.0))

        return replace(self, link_mass_scale=about_one(self.link_mass_scale), com_offset_m=k * self.com_offset_m,
                       friction_scale=about_one(self.friction_scale), kp_scale=about_one(self.kp_scale),
                       kd_scale=about_one(self.kd_scale),
                       extra_command_delay=(self.extra_command_delay[0], round(k * self.extra_command_delay[1])))


class Randomizer:
    """Applies a ``DomainRandomization`` to one simulator, restoring the nominal model first."""

    def __init__(self, sim: NaoSim, ranges: DomainRandomization) -> None:
        self.sim, self.ranges = sim, ranges
        m = sim.model
        root = m.body(mjcf.ROBOT_ROOT).id
        self._robot_bodies = np.array([b for b in range(m.nbody) if m.body_rootid[b] == root])
        self._ball_body = m.body(mjcf.BALL_BODY).id if sim.has_ball else None
        self._mass = m.body_mass.copy()
        self._inertia = m.body_inertia.copy()
        self._ipos = m.body_ipos.copy()
        self._friction = m.geom_friction.copy()
        self._light = (m.light_diffuse.copy(), m.light_ambient.copy(), m.vis.headlight.diffuse.copy(),
                       m.vis.headlight.ambient.copy())
        self._mat_rgba = m.mat_rgba.copy()
        self._carpet = m.material("carpet").id if sim.has_ball else None
        self._ball_mat = m.material("ball").id if sim.has_ball else None

    def apply(self, rng: np.random.Generator) -> int:
        """Draw and apply a randomization; returns the extra command delay [cycles]."""
        r, m = self.ranges, self.sim.model
        self.restore()
        bodies = self._robot_bodies
        scale = rng.uniform(*r.link_mass_scale, bodies.size)
        m.body_mass[bodies] = self._mass[bodies] * scale
        m.body_inertia[bodies] = self._inertia[bodies] * scale[:, None]
        m.body_ipos[bodies] = self._ipos[bodies] + rng.uniform(-r.com_offset_m, r.com_offset_m, (bodies.size, 3))
        m.geom_friction[:, 0] = self._friction[:, 0] * rng.uniform(*r.friction_scale)
        nu = m.nu
        self.sim.servos.set_gain_scale(rng.uniform(*r.kp_scale, nu), rng.uniform(*r.kd_scale, nu))
        if self._ball_body is not None:
            ball_scale = rng.uniform(*r.ball_mass_kg) / self._mass[self._ball_body]
            m.body_mass[self._ball_body] = self._mass[self._ball_body] * ball_scale
            m.body_inertia[self._ball_body] = self._inertia[self._ball_body] * ball_scale
        light = rng.uniform(*r.light_scale)
        m.light_diffuse[:] = self._light[0] * light
        m.light_ambient[:] = self._light[1] * light
        m.vis.headlight.diffuse[:] = self._light[2] * light
        m.vis.headlight.ambient[:] = self._light[3] * light
        if self._carpet is not None:
            m.mat_rgba[self._carpet, :3] = np.clip(self._mat_rgba[self._carpet, :3]
                                                   + rng.uniform(-r.carpet_tint, r.carpet_tint, 3), 0.0, 1.0)
            m.mat_rgba[self._ball_mat, :3] = self._mat_rgba[self._ball_mat, :3] * rng.uniform(*r.ball_tint, 3)
        mujoco.mj_setConst(m, self.sim.data)
        return int(rng.integers(r.extra_command_delay[0], r.extra_command_delay[1] + 1))

    def restore(self) -> None:
        """Back to the nominal model."""
        m = self.sim.model
        m.body_mass[:] = self._mass
        m.body_inertia[:] = self._inertia
        m.body_ipos[:] = self._ipos
        m.geom_friction[:] = self._friction
        m.light_diffuse[:], m.light_ambient[:] = self._light[0], self._light[1]
        m.vis.headlight.diffuse[:], m.vis.headlight.ambient[:] = self._light[2], self._light[3]
        m.mat_rgba[:] = self._mat_rgba
        self.sim.servos.set_gain_scale(1.0, 1.0)
