"""Changed dynamics (RAPPO's protocol): body masses, friction and gravity at ratios of their nominal values."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco

from raorl.evaluation import make_env
from raorl.robustness.records import Condition
from raorl.robustness_grid import DYNAMICS


class ScaledDynamics(gym.Wrapper):
    """Sets body masses, friction and gravity of a MuJoCo task to ratios of their nominal values.

    The nominal values are read once, when the wrapper is built, and the scaled values are
    written from them again at every reset: ratios never compound, and every episode simulates
    the intended model even if something else edited it in between. Only ``body_mass`` is scaled,
    not ``body_inertia`` (RAPPO's protocol). After the write MuJoCo's derived constants
    (``mj_setConst``: subtree masses, the constraint solver's inverse weights) are recomputed, so the
    model is the one an XML with these masses would compile to; without it the contact softness stays
    that of the nominal masses and ``subtree_com`` (which Ant's contact-force and Humanoid's
    observations are measured about) is off by the mass ratio. At ratio 1 the constants come out
    bit for bit as compiled.
    """

    def __init__(self, env: gym.Env, mass_ratio: float = 1.0, friction_ratio: float = 1.0,
                 gravity_ratio: float = 1.0) -> None:
        super().__init__(env)
        model = getattr(env.unwrapped, "model", None)
        if model is None or not hasattr(model, "body_mass"):
            raise ValueError(f"{env.spec.id if env.spec else env}: changed dynamics need a MuJoCo task (env.unwrapped.model)")
        self.ratios = (float(mass_ratio), float(friction_ratio), float(gravity_ratio))
        self._nominal = (model.body_mass.copy(), model.geom_friction.copy(), model.opt.gravity.copy())
        self._apply()

    def _apply(self) -> None:
        model = self.env.unwrapped.model
        mass, friction, gravity = self.ratios
        model.body_mass[:] = self._nominal[0] * mass
        model.geom_friction[:] = self._nominal[1] * friction
        model.opt.gravity[:] = self._nominal[2] * gravity
        mujoco.mj_setConst(model, self.env.unwrapped.data)  # the next reset overwrites the scratch state it leaves

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self._apply()
        return self.env.reset(**kwargs)


def make_perturbed_env(env_id: str, condition: Condition | None = None, max_episode_steps: int | None = None) -> gym.Env:
    """The task ``env_id``, with changed dynamics when ``condition`` is a dynamics perturbation."""
    env = make_env(env_id, **({} if max_episode_steps is None else {"max_episode_steps": max_episode_steps}))
    if condition is None or condition.perturbation not in DYNAMICS:
        return env
    return ScaledDynamics(env, condition.mass_ratio, condition.friction_ratio, condition.gravity_ratio)
