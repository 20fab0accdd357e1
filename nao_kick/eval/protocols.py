"""Leaderboard protocols: fixed, versioned definitions of what an entry is run on and how it is scored.

A protocol is a list of *conditions* (noise, ball observation, timing, randomization) and either episodes drawn
from v1's scenario (``episodes`` seeds from ``seed`` per condition) or fixed *targets* kicked ``attempts`` times
each. Its definition (``Protocol.definition``: its own fields and everything of the env they stand on — the
scenario's ranges, the success rule, the episode end, the randomization ranges, the noise levels and timings
it uses) is hashed (``Protocol.digest``); ``PUBLISHED`` holds the digest of every released version, so a
definition that changes without a version bump fails a test.

- ``standard`` (v1): v1's default conditions (nominal noise, rendered vision, randomized robot, 100 Hz), the
  scenario's ranges (ball offsets x −100…+40 mm, y ±40 mm; direction ±30°; distance 1–4 m), 200 episodes,
  seeds 0–199; v1's success rule.
- ``spl-best-kick`` (v1): the RoboCup SPL Best Kick Leaderboard 2025 on the 9 × 6 m field — the ball on the
  centre of the front edge of the own goal area, the robot behind it at its nominal kick spot (walking there is
  outside this project); targets the centre mark (3.9 m straight), the opposite penalty mark (7.1 m) and the
  opposite corner (8.92 m at 19.7°); 3 attempts a target (seeds fix noise and randomization); score = the sum
  over targets of the best attempt's rest distance to the target [cm], lower is better. An attempt that
  touches the ball more than once is void and scores the ball's start distance to the target (as if not
  kicked); a ball that leaves the field scores where it crossed the line.
- ``moving-ball`` (v1): ``standard`` with the ball moved after the command (100 episodes, seeds 0–99): 0.2–1 s
  after it the ball is displaced or set rolling, 50/50, to a new rest point in the scenario's ball box at least
  2 cm away; the target moves with the ball (``nao_kick.env.disturbances.MovingBall``).
- ``push`` (v1): ``standard`` with a ball (the SPL ball's size and mass) thrown at the torso from the left or
  right at 4–10 m/s, 0.05–0.4 s into the first single support (100 episodes, seeds 0–99;
  ``nao_kick.env.disturbances.Push``).
- ``v6`` (v1): ``standard`` at the V6 timing (83.3 Hz, 36 ms round trip).
- ``noise-sweep`` (v1): ``standard`` at noise none, nominal and harsh (100 episodes each).
- ``mismatch-sweep`` (v1): ``standard`` with the randomization ranges ×0 (the nominal robot), ×1, ×2 (100 episodes
  each).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass
from functools import cached_property

from nao_kick.robot import nao_v5 as nao

# What each scoring means, in words: part of every protocol's definition (change the words with the rule).
SCORING_RULES = {
    "rates": "v1's success rule and metrics per episode; rates with Wilson 95 % intervals",
    "spl-best-kick": "per target the best attempt's rest distance to the target; the sum over the targets in cm, "
                     "lower is better; an attempt touching the ball more than once scores the ball's start distance "
                     "to the target; a ball leaving the field scores where its straight path crossed the line; an "
                     "entry missing a target has no score",
}


@dataclass(frozen=True)
class Condition:
    """The conditions of one part of a protocol (``randomize``: the scale of v1's randomization ranges, 0 = off;
    ``disturbance``: a name of ``nao_kick.env.disturbances.DISTURBANCES`` or None)."""

    label: str
    noise: str = "nominal"
    ball_obs: str = "vision"
    timing: str = "v5"
    randomize: float = 1.0
    disturbance: str | None = None

    def fields(self) -> dict:
        """The condition as plain values; fields added after the first protocols appear only where they are set,
        so a published definition keeps its digest."""
        out = asdict(self)
        if out["disturbance"] is None:
            del out["disturbance"]
        return out


@dataclass(frozen=True)
class Target:
    """A fixed kick target, relative to the ball [m, deg] (robot frame: x towards the opposite goal)."""

    label: str
    distance_m: float
    direction_deg: float

    def point(self, ball_xy: tuple[float, float]) -> tuple[float, float]:
        """The target in field coordinates [m], for a ball at ``ball_xy``."""
        angle = math.radians(self.direction_deg)
        return ball_xy[0] + self.distance_m * math.cos(angle), ball_xy[1] + self.distance_m * math.sin(angle)


@dataclass(frozen=True)
class Protocol:
    name: str
    version: int
    conditions: tuple[Condition, ...]
    episodes: int = 0  # scenario episodes per condition (0 with targets)
    seed: int = 0  # the first seed
    targets: tuple[Target, ...] = ()
    attempts: int = 0  # per target
    ball_world_xy: tuple[float, float] | None = None  # [m] field coordinates of the ball (targets only)
    scoring: str = "rates"  # "rates" | "spl-best-kick"

    def __post_init__(self) -> None:
        if bool(self.targets) == bool(self.episodes):
            raise ValueError(f"protocol {self.name!r}: either scenario episodes or targets, not both or neither")
        if self.targets and (self.attempts < 1 or self.ball_world_xy is None):
            raise ValueError(f"protocol {self.name!r}: targets need attempts ≥ 1 and the ball's field position")
        from nao_kick.env.disturbances import DISTURBANCES

        for c in self.conditions:
            if c.disturbance is not None and c.disturbance not in DISTURBANCES:
                raise ValueError(f"protocol {self.name!r}: condition {c.label!r} has an unknown disturbance "
                                 f"{c.disturbance!r}; known: {list(DISTURBANCES)}")

    def definition(self) -> dict:
        """The protocol's fields and the env's definitions it stands on, as plain values."""
        import inspect

        from nao_kick.env import kick_env, kick_metrics
        from nao_kick.env.randomization import DomainRandomization
        from nao_kick.env.scenario import KickScenario
        from nao_kick.env.sensors.noise import noise_level
        from nao_kick.env.vision.observers import VisionConfig
        from nao_kick.robot.timing import timing_preset

        env_defaults = inspect.signature(kick_env.NaoKickEnv).parameters

        from nao_kick.env.disturbances import DISTURBANCES
        from nao_kick.env.disturbances import definition as disturbance_definition

        protocol_fields = {**asdict(self), "conditions": [c.fields() for c in self.conditions]}
        disturbances = {c.disturbance: disturbance_definition(DISTURBANCES[c.disturbance])
                        for c in self.conditions if c.disturbance}
        return {
            "protocol": protocol_fields,
            "env": "NaoKick-v1",
            "scenario": asdict(KickScenario()),
            "success": {k: getattr(kick_metrics, k) for k in ("DIRECTION_TOLERANCE_DEG", "DISTANCE_TOLERANCE",
                                                               "PEAK_TILT_DEG", "FINAL_TILT_DEG",
                                                               "TOUCH_SEPARATION_S", "MIN_TRAVEL_FOR_DIRECTION_M")},
            "episode": {k: getattr(kick_env, k) for k in ("EPISODE_CAP_S", "STILL_S", "STILL_LINEAR_SPEED",
                                                          "STILL_ANGULAR_SPEED", "FOOT_LOADED_KG", "FOOT_UNLOADED_KG")},
            "fall": {k: env_defaults[k].default for k in ("fall_height", "fall_tilt_deg")},
            "vision": asdict(VisionConfig()),
            "randomization": {c.label: asdict(DomainRandomization().scaled(c.randomize)) for c in self.conditions},
            "noise": {c.noise: asdict(noise_level(c.noise)) for c in self.conditions},
            "timing": {c.timing: asdict(timing_preset(c.timing)) for c in self.conditions},
            "scoring_rules": SCORING_RULES[self.scoring],
            **({"disturbances": disturbances} if disturbances else {}),
        }

    @cached_property
    def digest(self) -> str:
        """SHA-256 of ``definition()`` (computed once per process)."""
        return hashlib.sha256(json.dumps(self.definition(), sort_keys=True).encode()).hexdigest()

    @property
    def runs_per_condition(self) -> int:
        return self.episodes or len(self.targets) * self.attempts


def _field_target(label: str, x: float, y: float, ball: tuple[float, float]) -> Target:
    dx, dy = x - ball[0], y - ball[1]
    return Target(label, round(math.hypot(dx, dy), 4), round(math.degrees(math.atan2(dy, dx)), 3))


_HALF = nao.FIELD_LENGTH / 2
_SPL_BALL = (-_HALF + nao.GOAL_AREA[0], 0.0)  # the centre of the own goal area's front edge
_STANDARD = Condition("v1 defaults")

PROTOCOLS: dict[str, Protocol] = {p.name: p for p in (
    Protocol("standard", 1, (_STANDARD,), episodes=200, seed=0),
    Protocol("spl-best-kick", 1, (_STANDARD,), seed=0, attempts=3, ball_world_xy=_SPL_BALL, scoring="spl-best-kick",
             targets=(_field_target("centre mark", 0.0, 0.0, _SPL_BALL),
                      _field_target("penalty mark", _HALF - nao.PENALTY_MARK_DISTANCE, 0.0, _SPL_BALL),
                      _field_target("corner", _HALF, nao.FIELD_WIDTH / 2, _SPL_BALL))),
    Protocol("moving-ball", 1, (Condition("moving ball", disturbance="moving-ball"),), episodes=100, seed=0),
    Protocol("push", 1, (Condition("push", disturbance="push"),), episodes=100, seed=0),
    Protocol("v6", 1, (Condition("v6 timing", timing="v6"),), episodes=200, seed=0),
    Protocol("noise-sweep", 1, tuple(Condition(f"noise {n}", noise=n) for n in ("none", "nominal", "harsh")),
             episodes=100, seed=0),
    Protocol("mismatch-sweep", 1, tuple(Condition(f"randomization ×{k:g}", randomize=k) for k in (0.0, 1.0, 2.0)),
             episodes=100, seed=0),
)}

# The digest of every published (name, version): a changed definition needs a new version and a new line here.
PUBLISHED: dict[tuple[str, int], str] = {
    ("standard", 1): "be32e94b09bb27d123066b21c6a1c0b06e4f1716def3759638e0d8873e16abdf",
    ("spl-best-kick", 1): "264eef8678898f525dfa39676ad4313e548e0a71a160f559e936304da47e3c3b",
    ("moving-ball", 1): "4b6fec7c54f1302fa226aa403631ac975d1969086aa2d9b7578afba118c9d0b9",
    ("push", 1): "0ecd3a3f5948199c374efb2da3faafe199ddfd947f7489987acd39a007c0d8ac",
    ("v6", 1): "d7ed9d3526371534b80e9125c03d066f4c7ebe1040a64dd9a9b8ffc9cbcc4b69",
    ("noise-sweep", 1): "f8e84f0f8dbd4c8a9ad4f58de4b73cfbae86ec799e30f448aef6297567bf2d5e",
    ("mismatch-sweep", 1): "0188aa243b34ede11ae31b2e5dbcf0a8eddf6c9fcc6016f2141248089d181872",
}


def protocol(name: str) -> Protocol:
    if name not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {list(PROTOCOLS)}, got {name!r}")
    return PROTOCOLS[name]
