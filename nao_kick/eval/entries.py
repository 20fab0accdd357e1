"""What can be evaluated: a registered controller name (``nao-kick eval --controller``), a user's
``package.module:factory`` (a callable ``factory(robot_spec) -> controller``), a policy folder ``policy:DIR``
(``nao_kick.training.policy_dir``: the WBOSC plus a trained residual; ``--policy DIR``) or ``wbosc-residual``: the
released policy folder of the env's timing. That one is named here, not in the controller registry: the registry's
controllers run on the robot without stable-baselines3, which loading a trained policy needs."""

from __future__ import annotations

import importlib
from pathlib import Path

from nao_kick.controllers.registry import ControllerFactory, controller_names, make_controller

POLICY_PREFIX = "policy:"
RESIDUAL_ENTRY = "wbosc-residual"


def policy_entry(policy_dir: Path | str) -> str:
    """The entry name of a policy folder."""
    return POLICY_PREFIX + str(policy_dir)


def resolve_entry(entry: str, timing: str) -> str:
    """``wbosc-residual`` as the policy entry of the released residual at ``timing`` (records then carry the folder's
    hash; ``ValueError`` if none is released); any other entry as it is."""
    if entry != RESIDUAL_ENTRY:
        return entry
    from nao_kick.training.policy_dir import released_policy_dir

    return policy_entry(released_policy_dir(timing))


def entry_factory(entry: str) -> ControllerFactory:
    """The factory of an entry; ``ValueError`` saying what is wrong otherwise (before anything runs)."""
    if entry.startswith(POLICY_PREFIX):
        from nao_kick.training.policy_dir import policy_controller, read_card

        policy_dir = entry[len(POLICY_PREFIX):]
        read_card(policy_dir)
        return lambda spec: policy_controller(policy_dir, spec)
    if entry == RESIDUAL_ENTRY:  # resolved when the env's timing is known (records then carry no hash: the CLI
        # resolves it first with resolve_entry)
        from nao_kick.training.policy_dir import policy_controller, released_policy_dir

        return lambda spec: policy_controller(released_policy_dir(spec.timing), spec)
    if ":" in entry:
        module, _, name = entry.partition(":")
        try:
            factory = getattr(importlib.import_module(module), name)
        except (ImportError, AttributeError) as error:
            raise ValueError(f"entry {entry!r}: cannot load {name!r} from {module!r} ({error})") from error
        if not callable(factory):
            raise ValueError(f"entry {entry!r} is not callable")
        return factory
    if entry not in controller_names():
        raise ValueError(f"unknown entry {entry!r}; registered: {controller_names()} (or {RESIDUAL_ENTRY}, "
                         f"package.module:factory, or {POLICY_PREFIX}DIR)")
    return lambda spec: make_controller(entry, spec)


def entry_hashes(entries: list[str]) -> dict[str, str]:
    """The SHA-256 of every policy folder among ``entries`` (records and leaderboard runs carry them)."""
    from nao_kick.training.policy_dir import sha256

    return {e: sha256(e[len(POLICY_PREFIX):]) for e in entries if e.startswith(POLICY_PREFIX)}
