"""Every setting of the seed 002 study, with where it came from.

Seed 002 (Section V) trained PPO, DDPG and DDPG+HER with "the hyperparameters provided
by OpenAI as the best for training a Fetch 7-DoF robotic arm": OpenAI Baselines'
``baselines/her/experiment/config.py`` ``DEFAULT_PARAMS`` for DDPG(+HER) and
``baselines/ppo2/defaults.py`` ``mujoco()`` for PPO. Ours adds SAC+HER and TQC+HER with
rl-baselines3-zoo's Fetch settings (``hyperparams/tqc.yml`` ``FetchPush-v1``, the same
numbers as ``FetchSlide-v1`` and as the older ``hyperparams/her.yml``), and two that
learn from the physics oracle's demonstrations: ``ddpg_her_demo`` (DDPG+HER with a
demonstration buffer and a Q-filtered behaviour-cloning loss, Nair et al. 2018) and
``bc`` (behaviour cloning alone: the same actor fitted to the demonstrations, no reward
and no environment step; ``uses_reward`` False), and ``shot`` (the strike's aim and
size learnt from the demonstrations, the oracle's stroke playing them; stages 2 and 3,
``stages``).

:data:`ALGORITHMS` maps an algorithm name to its settings; each setting is a
``(value, source)`` pair. :func:`algorithm_settings` returns the values alone.
:data:`SIZES` holds the two study sizes (``small``: minutes on 2 cores; ``paper``: the
seed's 250k steps per run) and :data:`SMALL_OVERRIDES` the only settings that ``small``
changes (written into ``seed002.json`` as well).

Derived values
--------------
* ``gamma`` of DDPG(+HER) is Baselines' ``1 - 1 / T`` with ``T`` the episode length
  (80 actions here, so 0.9875); ``clip_return`` is ``1 / (1 - gamma)`` (80).
* ``tau`` is ``1 - polyak`` (Baselines keeps ``polyak`` of the old target weights), applied
  once per cycle (``target_update = "cycle"``), as Baselines does, not after each of the
  cycle's 40 updates.
* Baselines runs ``rollout_batch_size = 2`` episodes per cycle and then ``n_batches = 40``
  updates: here two environments step together (``n_envs = 2``) and 40 gradient steps
  follow every 80 steps of both (160 transitions, one full-length episode each).
* ``buffer_size`` is capped at the run's total steps: the buffer then never fills,
  which behaves exactly as Baselines' 1e6 buffer over a 250k-step run and saves memory
  and checkpoint size.
"""

from __future__ import annotations

import math
from typing import Any

from neurocoach._validate import InputError

__all__ = ["ALGORITHMS", "ALGORITHM_NAMES", "EEG_ALGORITHMS", "HER_ALGORITHMS", "SIZES",
           "SMALL_OVERRIDES", "STUDY", "TRAIN_ENV_SETTINGS", "algorithm_settings",
           "scaled_to_envs", "train_env_options"]

_BL_HER = "OpenAI Baselines baselines/her/experiment/config.py DEFAULT_PARAMS"
_BL_PREP = "OpenAI Baselines her/experiment/config.py prepare_params/configure_ddpg"
_BL_PPO = "OpenAI Baselines baselines/ppo2/defaults.py mujoco()"
_BL_RUN = ("OpenAI Baselines run.py: VecNormalize only for env_type 'mujoco'; "
           "Fetch tasks are env_type 'robotics'")
_ZOO = "rl-baselines3-zoo hyperparams/tqc.yml FetchPush-v1 (= FetchSlide-v1, her.yml)"
_ZOO_SAC = "rl-baselines3-zoo hyperparams/sac.yml FetchReach-v1 (its only Fetch SAC entry)"
_SB3 = "Stable-Baselines3 default (the source sets nothing)"
_SEED = "seed 002, Section V"
_OURS = "ours (see the module docstring)"
_NAIR = ("Nair et al. 2018, Overcoming exploration in RL with demonstrations "
         "(ICRA), Section IV")
_HER_INFO = (True, _OURS + ": the HER buffer keeps each step's info (SB3's copy_info_dict), "
             "so relabelled rewards keep the step's penalties and opponent positions, as "
             "compute_reward needs; SB3's default passes empty infos")

_BC_MEASURED = ("stage 3, one-off script on one set of 1000 demonstrations, 100 test "
                "episodes: 0.74 test success after 20k steps, 0.87 after 60k, 0.82 after "
                "120k")
_SHOT_MEASURED = ("stage 3, one-off script, 4500 demonstrations, 400 test starts "
                  "(SeedSequence 999-996, oracle 0.9275): 300 extra trees with leaves of "
                  "1 sample 0.8675, of 2 0.865, of 5 0.86; a random forest 0.855; 100 "
                  "extra trees 0.865")
_SHOT_SEEN = ("stage 3, one-off script, 600 starts held out of 4500 demonstrations "
              "(oracle 0.917), fitted on the other 3900: the seed's observation 0.872, "
              "with a size margin of 0.02 / 0.03 / 0.05 0.878 / 0.882 / 0.883; every "
              "blue ball seen 0.877, with margins 0.02 / 0.03 / 0.05 / 0.07 / 0.1 "
              "0.885 / 0.888 / 0.888 / 0.890 / 0.890")
_BC_DATA = ("stage 3, one-off script, 60k steps, the same 100 test episodes (oracle 0.97 "
            "on them): 1000 demonstrations 0.87 (0.83 with the learning rate decayed), "
            "4000 demonstrations 0.88 (0.90 decayed); 300 gave 0.65 after 20k steps")

_EPISODE_STEPS = 80  # PrecisionBall-v0's time limit (actions)
_GAMMA_HER = 1.0 - 1.0 / _EPISODE_STEPS

_BASELINES_DDPG: dict[str, tuple[Any, str]] = {
    "learning_rate": (1e-3, _BL_HER + " Q_lr = pi_lr = 0.001"),
    "batch_size": (256, _BL_HER + " batch_size (per MPI worker)"),
    "buffer_size": (1_000_000, _BL_HER + " buffer_size (capped at the run's steps)"),
    "tau": (0.05, _BL_HER + " polyak 0.95 (tau = 1 - polyak)"),
    "target_update": ("cycle", _BL_HER + " ddpg.py: update_target_net() once per cycle, "
                      "after the n_batches updates (not after each)"),
    "net_arch": ([256, 256, 256], _BL_HER + " layers 3, hidden 256"),
    "gamma": (_GAMMA_HER, _BL_PREP + " gamma = 1 - 1/T, T = 80 actions"),
    "n_envs": (2, _BL_HER + " rollout_batch_size 2"),
    "train_freq": (80, _BL_HER + " one T-step rollout per env per cycle (80 steps x 2 envs)"),
    "gradient_steps": (40, _BL_HER + " n_batches 40"),
    "learning_starts": (160, _BL_HER + " the first cycle (here its actions are uniform, "
                        "and SB3's first updates follow the second cycle)"),
    "random_eps": (0.3, _BL_HER + " random_eps; seed 002: 30 % random actions in training"),
    "noise_eps": (0.2, _BL_HER + " noise_eps (Gaussian std, fraction of max_u)"),
    "action_l2": (1.0, _BL_HER + " action_l2"),
    "clip_return": (True, _BL_PREP + " clip_return=True: targets clipped to [-1/(1-gamma), 0]"),
    "normalize": (True, _BL_HER + " norm_clip 5 (running mean/std of observations and goals)"),
    "clip_obs": (5.0, _BL_HER + " norm_clip"),
    "norm_eps": (0.01, _BL_HER + " norm_eps: her/normalizer.py floors each std at 0.01; "
                 "here SB3 VecNormalize's epsilon, added to the variance, is norm_eps**2"),
    "test_exploration": (False, _SEED + ": no random actions or noise at test"),
}

#: Baselines HER's DDPG: ``ddpg_her``'s settings, which its variants extend.
_BASELINES_DDPG_HER = {**_BASELINES_DDPG,
                       "replay_strategy": ("future", _BL_HER + " replay_strategy"),
                       "n_sampled_goal": (4, _BL_HER + " replay_k 4 (future_p = 0.8)"),
                       "her_copy_info": _HER_INFO}

#: Issue 23's ablations' own settings, each shared by its run and the combined one.
_SEED_REWARD = {"train_our_penalties": (False, _SEED + "'s reward in training: no foul or "
                                        "out-of-court penalty (ours); test episodes keep "
                                        "v0's rules")}
_BALL_MOVED = {"moved_batch_fraction": (0.5, "Zhao and Tresp 2018 (energy-based hindsight "
                                        "prioritisation) draw episodes in which the object "
                                        "moved more often; here half of each batch comes "
                                        "from episodes in which the red ball moved over "
                                        "0.01 m (stages 2-3: the achieved goal is the "
                                        "ball)")}

ALGORITHMS: dict[str, dict[str, Any]] = {
    "ppo": {
        "class": "PPO", "her": False,
        "settings": {
            "n_steps": (2048, _BL_PPO + " nsteps"),
            "batch_size": (128, _BL_PPO + " nminibatches 32 (2048 x 2 envs / 32)"),
            "n_epochs": (10, _BL_PPO + " noptepochs"),
            "learning_rate": (3e-4, _BL_PPO + " lr 3e-4 (linear decay to 0)"),
            "linear_lr_decay": (True, _BL_PPO + " lr = lambda f: 3e-4 * f"),
            "gamma": (0.99, _BL_PPO + " gamma"),
            "gae_lambda": (0.95, _BL_PPO + " lam"),
            "clip_range": (0.2, _BL_PPO + " cliprange"),
            "ent_coef": (0.0, _BL_PPO + " ent_coef"),
            "net_arch": ({"pi": [64, 64], "vf": [64, 64]},
                         _BL_PPO + " mlp 2x64 tanh, value_network 'copy'"),
            "n_envs": (2, _SEED + ": two parallel rollouts per core"),
            "normalize": (False, _BL_RUN),
        },
    },
    "ddpg": {
        "class": "BaselinesDDPG", "her": False,
        "settings": {**_BASELINES_DDPG,
                     "replay_strategy": ("none", _BL_HER + " replay_strategy 'none' "
                                         "(Baselines' DDPG without HER)")},
    },
    "ddpg_her": {
        "class": "BaselinesDDPG", "her": True,
        "settings": {**_BASELINES_DDPG_HER},
    },
    # issue 23's first ablation: trained on the seed's reward only, tested on v0's
    "ddpg_her_seed_reward": {
        "class": "BaselinesDDPG", "her": True,
        "settings": {**_BASELINES_DDPG_HER, **_SEED_REWARD},
    },
    # issue 23's second: half the training episodes start with the gripper near the red
    # ball (Andrychowicz et al. 2017 start half with the object in hand); v0's rules
    "ddpg_her_near_ball": {
        "class": "BaselinesDDPG", "her": True,
        "settings": {**_BASELINES_DDPG_HER,
                     "train_near_ball_start": (0.5, "Andrychowicz et al. 2017, HER's "
                                               "pick-and-place: half of the training "
                                               "episodes start near the object (here the "
                                               "gripper 0.07-0.12 m from the red ball); "
                                               "test episodes keep v0's starts")},
    },
    # issue 23's third: a curriculum from stage 2, the jack's spawn region widened
    "ddpg_her_curriculum": {
        "class": "BaselinesDDPG", "her": True, "stages": (3,),
        "settings": {**_BASELINES_DDPG_HER,
                     "train_jack_spread": (0.0, _OURS + ": training starts on stage 2's "
                                           "jacks (within reach), so the run starts from "
                                           "its own stage-2 policy; test episodes keep "
                                           "v0's (jack_spread 1)"),
                     "jack_spread_widen": ((0.2, 0.8), _OURS + ": the jack's region widens "
                                           "linearly to v0's whole court between 20 % "
                                           "and 80 % of the run's steps (Bengio et al. "
                                           "2009's curriculum: easy examples first)")},
    },
    # issue 23's fourth: half of each batch from episodes in which the red ball moved
    "ddpg_her_ball_moved": {
        "class": "BaselinesDDPG", "her": True, "stages": (2, 3),
        "settings": {**_BASELINES_DDPG_HER, **_BALL_MOVED},
    },
    # issue 23's fifth ablation: the two that gained, together (the seed's reward in
    # training, half of each batch from ball-moved episodes)
    "ddpg_her_seed_reward_ball_moved": {
        "class": "BaselinesDDPG", "her": True, "stages": (2, 3),
        "settings": {**_BASELINES_DDPG_HER, **_SEED_REWARD, **_BALL_MOVED},
    },
    "ddpg_her_demo": {
        "class": "DemoDDPG", "her": True,
        "settings": {**_BASELINES_DDPG_HER,
                     "demo_episodes": (1000, _NAIR + ": demonstrations of the physics "
                                       "oracle (Nair et al. used 100 for stacking)"),
                     "demo_batch_size": (128, _NAIR + ": 128 demonstration samples per "
                                         "update"),
                     "bc_weight": (1000.0, _OURS + ": behaviour cloning's weight against "
                                   "the mean -Q term (Nair et al.'s lambda2/lambda1 with a "
                                   "summed BC loss over 128 samples is about 1000); stage "
                                   "2 at 30k steps: 0.33 test success over 100 episodes "
                                   "(docs/seed002_study.md), 0.22 with 200 demos and weight 100")},
    },
    "bc": {
        "class": "BC", "her": False, "uses_reward": False,
        "settings": {**_BASELINES_DDPG,
                     "buffer_size": (1000, _OURS + ": unused (BC never steps the env)"),
                     "demo_episodes": (4000, _OURS + ": more demonstrations clone the "
                                       "strike closer; " + _BC_DATA),
                     "demo_relabel": (False, _OURS + ": the demonstrated goals only"),
                     "pretrain_steps": (60_000, _OURS + ": Adam at the actor's "
                                        "learning rate, batch 256; " + _BC_MEASURED
                                        + "; stage-3 study with 4000 demonstrations: "
                                        "150k steps gave 0.80 and 0.82 test success "
                                        "(seeds 0, 1) against 60k's 0.84 and 0.85"),
                     "pretrain_lr_decay": (True, _OURS + ": the learning rate falls "
                                           "linearly to 1 % over the steps; " + _BC_DATA)},
    },
    "shot": {
        "class": "SHOT", "her": False, "uses_reward": False, "stages": (2, 3),
        "settings": {
            "demo_episodes": (4000, _OURS + ": the oracle's demonstrations, as many as "
                              "bc's; each gives its first observation and its strike"),
            "n_estimators": (100, _OURS + ": extra trees; " + _SHOT_MEASURED),
            "min_samples_leaf": (1, _OURS + ": leaves of one demonstration keep the "
                                 "oracle's jumps between shots apart; " + _SHOT_MEASURED),
            "observe_opponents": (True, _OURS + ": the env adds every blue ball to the "
                                  "observation (the seed's shows the one closest to the "
                                  "jack, and the one in the way may be the other); "
                                  + _SHOT_SEEN),
            "size_margin": (0.05, _OURS + ": added to the predicted size, a strike a "
                            "little too soft stops short, one a little too hard still "
                            "wins; " + _SHOT_SEEN),
            "n_envs": (2, _OURS + ": worker processes that plan the demonstrations"),
        },
    },
    "sac_her": {
        "class": "SAC", "her": True,
        "settings": {
            "learning_rate": (1e-3, _ZOO), "batch_size": (2048, _ZOO),
            "buffer_size": (1_000_000, _ZOO + " (capped at the run's steps)"),
            "gamma": (0.95, _ZOO), "tau": (0.05, _ZOO),
            "net_arch": ([512, 512, 512], _ZOO), "n_critics": (2, _ZOO),
            "ent_coef": ("auto", _ZOO_SAC), "learning_starts": (100, _SB3),
            "train_freq": (1, _SB3), "gradient_steps": (1, _SB3),
            "replay_strategy": ("future", _ZOO), "n_sampled_goal": (4, _ZOO),
            "her_copy_info": _HER_INFO,
            "n_envs": (1, _ZOO + " (n_envs not set: 1)"),
            "normalize": (False, _ZOO + " (normalize not set)"),
        },
    },
    "tqc_her": {
        "class": "TQC", "her": True,
        "settings": {
            "learning_rate": (1e-3, _ZOO), "batch_size": (2048, _ZOO),
            "buffer_size": (1_000_000, _ZOO + " (capped at the run's steps)"),
            "gamma": (0.95, _ZOO), "tau": (0.05, _ZOO),
            "net_arch": ([512, 512, 512], _ZOO), "n_critics": (2, _ZOO),
            "ent_coef": ("auto", "sb3-contrib TQC default"),
            "top_quantiles_to_drop_per_net": (2, "sb3-contrib TQC default"),
            "n_quantiles": (25, "sb3-contrib TQC default"),
            "learning_starts": (100, _SB3), "train_freq": (1, _SB3),
            "gradient_steps": (1, _SB3),
            "replay_strategy": ("future", _ZOO), "n_sampled_goal": (4, _ZOO),
            "her_copy_info": _HER_INFO,
            "n_envs": (1, _ZOO + " (n_envs not set: 1)"),
            "normalize": (False, _ZOO + " (normalize not set)"),
        },
    },
}

ALGORITHM_NAMES = tuple(ALGORITHMS)
HER_ALGORITHMS = tuple(k for k, v in ALGORITHMS.items() if v["her"])
#: Agents that may learn from EEG rewards: no hindsight relabelling (a relabelled goal
#: was never shown to the observer, so no decoded outcome exists for it) and a reward
#: to learn from (behaviour cloning has none).
EEG_ALGORITHMS = tuple(k for k, v in ALGORITHMS.items()
                       if not v["her"] and v.get("uses_reward", True))

#: Settings that the small size changes (SAC/TQC's 3 x 512 critics at batch 2048
#: update about once a second on one CPU core: 2 x 64 at batch 256 as in the zoo's
#: FetchReach entry keeps small in minutes; 10 demonstrations instead of 1000, which take
#: 6-10 minutes to plan on one core (bc's 4000: 15 minutes in 2 processes); 500 steps of
#: behaviour cloning instead of 60k). Nothing else differs from paper.
SMALL_OVERRIDES: dict[str, dict[str, Any]] = {
    "sac_her": {"batch_size": 256, "net_arch": [64, 64]},
    "tqc_her": {"batch_size": 256, "net_arch": [64, 64]},
    "ppo": {"n_steps": 256, "batch_size": 64},
    "ddpg_her_demo": {"demo_episodes": 10},
    "bc": {"demo_episodes": 10, "pretrain_steps": 500},
    "shot": {"demo_episodes": 10},
}

#: The study's structure: what is trained for which figure or table.
STUDY: dict[str, Any] = {
    "stage_algorithms": (["ppo", "ddpg", "ddpg_her", "ddpg_her_demo", "bc", "shot",
                          "sac_her", "tqc_her"],
                         _SEED + " Fig. 3 (PPO, DDPG, DDPG+HER) and ours"),
    "default_condition": ("default:0.1", _SEED + " Section IV default scene, wood 0.1"),
    "table_algorithm": ("ddpg_her", _SEED + " Table I (its final model)"),
    "table_stage": (3, _SEED + " Table I (the final stage)"),
    "table_conditions": ([f"{b}:{f}" for b in ("boccia", "bocce") for f in (0.1, 0.4, 0.7, 1.0)],
                         _SEED + " Table I: 275 g and 920 g x friction 0.1-1.0"),
    "eeg_algorithm": ("ppo", _OURS + ": an agent without HER (relabelled goals were never "
                      "seen by an observer) that learns stage 1 within small's budget "
                      "(DDPG without HER did not in 2000 steps)"),
    "converge_window": (5, _OURS + ": moving average over 5 evaluations"),
    "converge_tolerance": (0.05, _OURS + ": within 5 points of the final level"),
}

#: The two sizes. ``eval_freq`` counts transitions (all envs together).
SIZES: dict[str, dict[str, Any]] = {
    "paper": {
        "total_timesteps": 250_000, "n_seeds": 3, "stages": [1, 2, 3],
        "algorithms": ["ppo", "ddpg", "ddpg_her", "ddpg_her_demo", "sac_her", "tqc_her"],
        "table_conditions": STUDY["table_conditions"][0],
        "eval_freq": 5_000, "n_eval_episodes": 20, "n_final_episodes": 100,
        "checkpoint_freq": 25_000, "anchor_episodes": 100,
        "eeg_stage": 1, "eeg_algorithm": "ppo",
        "eeg_accuracies": [1.0, 0.95, 0.9, 0.8, 0.7], "eeg_models": ["raw", "surrogate"],
    },
    # the seed's own data budget: Baselines HER on 12 MPI workers x 2 rollouts, 80 epochs
    # of 50 cycles (80 x 50 x 24 episodes x 80 steps = 7.68 M steps a run), evaluated
    # and checkpointed once an epoch (96,000 steps; 20 test episodes as paper's, where
    # Baselines ran 10 per worker); DDPG+HER at stage 3, Table I
    "seed-scale": {
        "total_timesteps": 7_680_000, "n_seeds": 3, "stages": [3],
        "algorithms": ["ddpg_her"],
        "table_conditions": STUDY["table_conditions"][0],
        "eval_freq": 96_000, "n_eval_episodes": 20, "n_final_episodes": 100,
        "checkpoint_freq": 96_000, "anchor_episodes": 100, "n_envs": 24,
        "eeg_stage": 1, "eeg_algorithm": "ppo",
        "eeg_accuracies": [1.0], "eeg_models": ["raw"], "eeg": False,
    },
    "small": {
        "total_timesteps": 2_000, "n_seeds": 1, "stages": [1, 3],
        "algorithms": ["ppo", "ddpg", "ddpg_her", "ddpg_her_demo", "sac_her", "tqc_her"],
        "table_conditions": ["boccia:0.4", "bocce:0.4"],
        "eval_freq": 1_000, "n_eval_episodes": 5, "n_final_episodes": 10,
        "checkpoint_freq": 1_000, "anchor_episodes": 5,
        "eeg_stage": 1, "eeg_algorithm": "ppo",
        "eeg_accuracies": [1.0, 0.8, 0.6], "eeg_models": ["raw", "surrogate"],
    },
}


#: What ``n_envs`` scales per Baselines class, in proportion to ``n_envs`` over the
#: algorithm's own (:func:`scaled_to_envs`).
_SCALED_WITH_ENVS = {"BaselinesDDPG": ("batch_size", "learning_starts", "buffer_size"),
                     "DemoDDPG": ("batch_size", "learning_starts", "buffer_size",
                                  "demo_batch_size"),
                     "PPO": ("batch_size",)}


def scaled_to_envs(name: str, values: dict[str, Any], n_envs: int) -> dict[str, Any]:
    """Algorithm ``name``'s settings with ``n_envs`` environments, scaled as the seed's MPI.

    Baselines HER runs ``rollout_batch_size = 2`` episodes per MPI worker and cycle, then
    ``n_batches = 40`` updates on ``batch_size = 256`` transitions per worker, the
    workers' gradients averaged, each worker with a replay buffer of its own: with
    ``n_envs`` environments (``n_envs / 2`` workers) a cycle is one episode per
    environment (``train_freq`` stays 80 steps per environment), then 40 updates on
    ``128 * n_envs`` transitions (the seed's 12 workers: 24 environments, 3,072), the
    buffer and the warm-up (``learning_starts``) grow in proportion, as the
    demonstration batch of ``ddpg_her_demo`` does. Baselines' ppo2 keeps its
    ``nminibatches`` per update whatever the workers: the minibatch grows in proportion.
    Everything is scaled from the values at hand (the ``small`` overrides included), by
    ``n_envs`` over the algorithm's own. Other algorithms (rl-zoo's SAC and TQC, ours)
    only get ``n_envs``.
    """
    own = int(values["n_envs"])
    values = dict(values, n_envs=int(n_envs))
    for key in _SCALED_WITH_ENVS.get(ALGORITHMS[name]["class"], ()):
        if key in values:
            values[key] = max(1, int(values[key]) * int(n_envs) // own)
    return values


def algorithm_settings(name: str, size: str = "paper", n_envs: int | None = None
                       ) -> dict[str, Any]:
    """Return algorithm ``name``'s setting values (no sources) at ``size``.

    ``n_envs``, where given, replaces each algorithm's own number of environments, with
    the batch scaled as the seed's MPI workers did (:func:`scaled_to_envs`).
    """
    values = {k: v[0] for k, v in ALGORITHMS[name]["settings"].items()}
    if size == "small":
        values.update(SMALL_OVERRIDES.get(name, {}))
    if n_envs is not None:
        values = scaled_to_envs(name, values, n_envs)
    return values


#: Ball sets of :class:`~neurocoach.world.precision_ball.env.PrecisionBallEnv`.
BALLS = ("default", "bocce", "boccia")


def parse_condition(text: str) -> tuple[str, float]:
    """Parse ``"ball:friction"`` (e.g. ``"bocce:0.4"``) into ``(ball, friction)``.

    Raises :class:`InputError` for an unknown ball or a friction outside (0, 2].
    """
    ball, sep, fric = str(text).partition(":")
    if not sep:
        raise InputError(f"a condition must read ball:friction, e.g. 'bocce:0.4'; got {text!r}.")
    if ball not in BALLS:
        raise InputError(f"condition ball must be one of {', '.join(map(repr, BALLS))}; "
                         f"got {ball!r} in {text!r}.")
    try:
        friction = float(fric)
    except ValueError:
        raise InputError(
            f"condition friction must be a number; got {fric!r} in {text!r}.") from None
    if not (0.0 < friction <= 2.0) or not math.isfinite(friction):
        raise InputError(f"condition friction must lie in (0, 2]; got {fric} in {text!r}.")
    return ball, friction


#: Algorithm settings that are ``PrecisionBallEnv`` keyword arguments (how the agent's
#: env is made), not the agent's own.
ENV_SETTINGS = ("observe_opponents",)


def env_options(settings: dict[str, Any] | None) -> dict[str, Any]:
    """The env keyword arguments among an algorithm's settings (:data:`ENV_SETTINGS`)."""
    return {k: settings[k] for k in ENV_SETTINGS if settings and k in settings}


#: Settings that change the training environments only (setting -> env keyword):
#: evaluation and test episodes always play ``neurocoach/PrecisionBall-v0``'s rules.
TRAIN_ENV_SETTINGS = {"train_our_penalties": "our_penalties",
                      "train_near_ball_start": "near_ball_start",
                      "train_jack_spread": "jack_spread"}


def train_env_options(settings: dict[str, Any] | None) -> dict[str, Any]:
    """The training envs' keyword arguments among an algorithm's settings
    (:data:`TRAIN_ENV_SETTINGS`)."""
    return {env: settings[k] for k, env in TRAIN_ENV_SETTINGS.items()
            if settings and k in settings}


def env_kwargs(stage: int, condition: str, settings: dict[str, Any] | None = None
               ) -> dict[str, Any]:
    """Keyword arguments of ``PrecisionBallEnv`` for a stage and a ``ball:friction``,
    with the env options among an algorithm's ``settings`` (:func:`env_options`)."""
    ball, friction = parse_condition(condition)
    return {"stage": int(stage), "ball": ball, "friction": friction,
            **env_options(settings)}
