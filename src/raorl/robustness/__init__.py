"""Robustness of trained agents: attacked observations and changed dynamics (paper Section 5.3).

Two families of perturbation, each swept over a grid of magnitudes, for every seed of every run:

* **Observation attacks** (RORL's evaluation protocol, Yang et al. 2022, and their
  ``attackers/attacker.py``). At every step the raw observation ``s`` is replaced by an ``s~`` in
  the L-inf ball ``|s~ - s| <= eps * std`` (``std`` = the dataset's per-dimension state std):

  - ``random``: ``s~`` uniform in the ball;
  - ``min_q``: minimise the agent's own critic ``Q(s, pi(s~))``. As in RORL the critic is evaluated
    at the *true* state with the action the policy takes at the *perturbed* state: the attacker
    picks what the agent sees so that what it then does is worst by its own value estimate;
  - ``action_diff``: maximise ``||pi(s~) - pi(s)||^2`` (RORL maximises a KL between Gaussian
    policies; our agents are deterministic, so the squared action distance takes its place).

  Each non-random attack comes in two orders. *Zero order* (RORL's default): the best of 50
  uniform samples in the ball and the clean state. *First order*: ``k`` signed-gradient steps of
  size ``eps * std / k`` projected back onto the ball (PGD, Madry et al. 2018). ``min_q`` starts
  at the clean state, so ``k = 1`` is an FGSM step (the step of the paper's Eq. 5, on this attack's
  objective rather than the training adversary's V(s~)) and ``k`` steps
  reach every corner of the ball; ``action_diff`` starts at a uniform point of the ball as RORL
  does, because the gradient of ``||pi(s~) - pi(s)||^2`` vanishes at ``s~ = s`` and a clean start
  would never move.

  Randomness is reproducible: the key of episode ``i`` at time step ``t`` is
  ``fold_in(fold_in(key(seed), i), t)``, so the noise an episode meets depends neither on the
  other episodes in the batch nor on eps (the same uniform draws are rescaled, which gives
  common random numbers along an eps curve and across agents).

* **Changed dynamics** (RAPPO's protocol, Lien et al. 2023): the simulator's body
  masses (``model.body_mass``), friction coefficients (``model.geom_friction``) or gravity
  (``model.opt.gravity``) are set to ``ratio x`` their nominal values, one factor at a time, or
  on a mass x friction grid. All three friction columns (sliding, torsional, rolling) are scaled,
  as RAPPO's evaluation code writes each geom's whole friction vector; the v5 locomotion tasks use
  condim-3 contacts, in which only the sliding coefficient acts, so this equals scaling the sliding
  column. Only ``body_mass`` is scaled (not ``body_inertia``), as in RAPPO's code; MuJoCo's derived
  constants are then recomputed (``mj_setConst``), so subtree masses and contact softness follow the
  new masses (writing ``body_mass`` alone leaves them at the nominal model's values).

Results are appended point by point to ``points.jsonl`` in the output directory, so an interrupted
evaluation restarted with the same directory computes only the missing points; ``results.json`` and
``results.csv`` hold every point of the directory once the evaluation finishes.

The package's rooms: :mod:`~raorl.robustness.agents` (trained seeds as agents),
:mod:`~raorl.robustness.attacks`, :mod:`~raorl.robustness.dynamics`,
:mod:`~raorl.robustness.records` (conditions, records and their files),
:mod:`~raorl.robustness.evaluate` (sweeps over agents x conditions), :mod:`~raorl.robustness.plots`
and :mod:`~raorl.robustness.cli`. What a sweep varies is declared in :mod:`raorl.robustness_grid`.
"""


from raorl.robustness.agents import Agent, AgentLoader, load_agent, load_agents
from raorl.robustness.attacks import ZERO_ORDER_SAMPLES, AttackConfig, ObservationAttack, perturb_observations, step_keys
from raorl.robustness.cli import RobustnessArgs, run_robustness_cli
from raorl.robustness.dynamics import ScaledDynamics, make_perturbed_env
from raorl.robustness.evaluate import evaluate_point, evaluate_robustness, robustness_conditions
from raorl.robustness.plots import mass_friction_grid, plot_mass_friction_heatmap, plot_robustness, seed_curve
from raorl.robustness.records import (
    POINTS_FILE,
    RESULTS_CSV,
    RESULTS_JSON,
    Condition,
    ResultsError,
    RobustnessRecord,
    load_results,
    write_results,
)
from raorl.robustness_grid import DEFAULT_EPS, DEFAULT_RATIOS

__all__ = [
    "DEFAULT_EPS", "DEFAULT_RATIOS", "POINTS_FILE", "RESULTS_CSV", "RESULTS_JSON", "ZERO_ORDER_SAMPLES",
    "Agent", "AgentLoader", "AttackConfig", "Condition", "ObservationAttack", "ResultsError", "RobustnessArgs",
    "RobustnessRecord", "ScaledDynamics", "evaluate_point", "evaluate_robustness", "load_agent", "load_agents",
    "load_results", "make_perturbed_env", "mass_friction_grid", "perturb_observations", "plot_mass_friction_heatmap",
    "plot_robustness", "robustness_conditions", "run_robustness_cli", "seed_curve", "step_keys", "write_results",
]
