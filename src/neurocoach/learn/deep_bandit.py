"""The ring-throw comparison as a one-step Gymnasium environment, for deep RL baselines.

Each state of the ring-throw game is a separate bandit (a throw does not change the
state), so for a Stable-Baselines3 agent the game is a *contextual bandit*: an episode
is one throw. :class:`ThrowBanditEnv` observes the state, takes a throw, returns the
reward of the decoded outcome and ends the episode.

Observation (``observation``)
    ``"features"`` (default): the state's bins as three numbers in [-1, 1], shape (3,),
    float32: distance bin (4, 5, 6, 7 ft -> -1, -1/3, 1/3, 1), tilt bin and pan bin
    (-1, 0, 1). Neighbouring boxes need similar throws, so a network can share what it
    learns across states. ``"onehot"``: the state index one-hot, shape (36,): no
    similarity between neighbouring boxes is given (the network's biases and output
    layer are still shared by all states, so it still pools what holds everywhere).
Action (``action``): a throw of the grid (:class:`~neurocoach.learn.throw_actions.ThrowGrid`)
    ``"multidiscrete"``: ``MultiDiscrete(dims)``, one categorical head per grid dimension
    (elevation, along offset, left offset), for PPO and A2C. ``"discrete"``: the flat
    ``Discrete(prod(dims))`` (210 throws of the grid), for DQN and QR-DQN. A flat head
    over seed 000's own 2**18 junction cells would be 262,144 outputs, times QR-DQN's
    200 quantiles 52 million outputs: behind SB3's default 64-unit layer that is 3.4
    billion weights, 13 GB as float32 (27 GB with the target network, before Adam's
    two moments), which is why no deep learner acts on the junction cells.
    ``"box"``: the three grid dimensions as a continuous ``Box(-1, 1, (3,))``, for SAC
    and TD3; each coordinate is snapped to the nearest level of its dimension
    (:func:`box_to_levels`), so a continuous agent throws exactly the grid's throws and
    draws from the same trials as every other learner.
Reward
    ``outcome(state, action_index) -> float`` (in the comparison: the reward model's
    reward of the decoded outcome of that state's next throw, keyed by run, state,
    action and t). Without one the env is a standalone bandit: the throw goes in with
    ``success_probability[state, action]`` (drawn from ``self.np_random``) and the
    reward is 1 or 0.

The state is fixed (``state=s``: one env per state in a vectorised env, as the
comparison steps every state's trial ``t`` together) or drawn uniformly at reset.
"""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np

from neurocoach._validate import InputError, check_int, check_option
from neurocoach.world.ring_throw import (
    DISTANCES_FT,
    N_STATES,
    PAN_BINS_DEG,
    TILT_BINS_DEG,
)

__all__ = [
    "OBSERVATIONS",
    "ACTIONS",
    "state_features",
    "box_to_levels",
    "action_index",
    "ThrowBanditEnv",
]

OBSERVATIONS = ("features", "onehot")
ACTIONS = ("multidiscrete", "discrete", "box")


def state_features(states) -> np.ndarray:
    """The (distance, tilt, pan) bins of states as numbers in [-1, 1], shape (n, 3), float32."""
    s = np.atleast_1d(np.asarray(states, dtype=np.int64))
    if np.any((s < 0) | (s >= N_STATES)):
        bad = s[(s < 0) | (s >= N_STATES)][0]
        raise InputError(f"states must lie in [0, {N_STATES - 1}]; got {bad}.")
    n_tilt, n_pan = len(TILT_BINS_DEG), len(PAN_BINS_DEG)
    pan, rest = s % n_pan, s // n_pan
    tilt, distance = rest % n_tilt, rest // n_tilt
    scale = lambda i, n: 2.0 * i / (n - 1) - 1.0  # noqa: E731
    return np.stack([scale(distance, len(DISTANCES_FT)), scale(tilt, n_tilt),
                     scale(pan, n_pan)], axis=1).astype(np.float32)


def box_to_levels(x, dims) -> np.ndarray:
    """Snap continuous actions in [-1, 1] to the nearest level of each dimension.

    Parameters
    ----------
    x : array-like of shape (n, n_dims) or (n_dims,)
        Coordinates (clipped to [-1, 1]); level ``i`` of a dimension with ``n_d`` levels
        sits at ``-1 + 2 i / (n_d - 1)``.
    dims : sequence of int
        Levels per dimension.

    Returns
    -------
    ndarray of int, shape (n, n_dims)
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    d = np.asarray(dims)
    if x.shape[1] != len(d):
        raise InputError(f"actions must have {len(d)} coordinates; got shape {x.shape}.")
    return np.rint((np.clip(x, -1.0, 1.0) + 1.0) / 2.0 * (d - 1)).astype(np.int64)


def action_index(action, kind: str, dims) -> np.ndarray:
    """The grid action index (mixed radix, first dimension most significant) of agent actions.

    Parameters
    ----------
    action : array-like
        Shape (n,) for ``"discrete"``, (n, n_dims) for ``"multidiscrete"`` (levels) and
        ``"box"`` (coordinates in [-1, 1]); a single action without the leading axis.
    kind : {"multidiscrete", "discrete", "box"}
    dims : sequence of int

    Returns
    -------
    ndarray of int, shape (n,)
    """
    check_option("action", kind, ACTIONS)
    dims = tuple(int(d) for d in dims)
    if kind == "discrete":
        a = np.atleast_1d(np.asarray(action)).astype(np.int64).ravel()
        if np.any((a < 0) | (a >= int(np.prod(dims)))):
            raise InputError(f"discrete actions must lie in [0, {int(np.prod(dims)) - 1}].")
        return a
    if kind == "box":
        levels = box_to_levels(action, dims)
    else:
        levels = np.atleast_2d(np.asarray(action)).astype(np.int64)
        if levels.shape[1] != len(dims) or np.any((levels < 0) | (levels >= np.asarray(dims))):
            raise InputError(f"multidiscrete actions must be levels below {dims}; got {action!r}.")
    radix = np.array([int(np.prod(dims[i + 1:])) for i in range(len(dims))], dtype=np.int64)
    return levels @ radix


class ThrowBanditEnv(gym.Env):
    """One throw per episode at a ring-throw box: a contextual bandit.

    Parameters
    ----------
    dims : sequence of int, default (6, 7, 5)
        Levels of the grid's dimensions (:attr:`ThrowGrid.dims`).
    action : {"multidiscrete", "discrete", "box"}, default "multidiscrete"
    observation : {"features", "onehot"}, default "features"
    state : int, optional
        A fixed state; default drawn uniformly at each reset.
    outcome : callable, optional
        ``outcome(state, action_index) -> reward``.
    success_probability : ndarray of shape (36, prod(dims)), optional
        The standalone bandit's success probabilities (used when ``outcome`` is None;
        default 0.5 everywhere).

    Notes
    -----
    ``info`` of :meth:`step` holds ``state`` and ``action_index`` (the grid throw).
    """

    metadata = {"render_modes": []}

    def __init__(self, dims=(6, 7, 5), *, action: str = "multidiscrete",
                 observation: str = "features", state: int | None = None,
                 outcome: Callable[[int, int], float] | None = None,
                 success_probability=None) -> None:
        super().__init__()
        self.dims = tuple(int(check_int("dims[i]", d, min_value=2)) for d in dims)
        self.n_actions = int(np.prod(self.dims))
        self.action_kind = check_option("action", action, ACTIONS)
        self.observation_kind = check_option("observation", observation, OBSERVATIONS)
        self.fixed_state = None if state is None else check_int(
            "state", state, min_value=0, max_value=N_STATES - 1)
        if outcome is None:
            p = (np.full((N_STATES, self.n_actions), 0.5) if success_probability is None
                 else np.asarray(success_probability, dtype=float))
            if p.shape != (N_STATES, self.n_actions) or np.any((p < 0) | (p > 1)):
                raise InputError(f"success_probability must be probabilities of shape "
                                 f"({N_STATES}, {self.n_actions}); got {p.shape}.")
            self.success_probability = p
        self.outcome = outcome
        if self.action_kind == "multidiscrete":
            self.action_space = gym.spaces.MultiDiscrete(np.array(self.dims, dtype=np.int64))
        elif self.action_kind == "discrete":
            self.action_space = gym.spaces.Discrete(self.n_actions)
        else:
            self.action_space = gym.spaces.Box(-1.0, 1.0, (len(self.dims),), dtype=np.float32)
        if self.observation_kind == "features":
            self.observation_space = gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        else:
            self.observation_space = gym.spaces.Box(0.0, 1.0, (N_STATES,), dtype=np.float32)
        self._state = 0 if self.fixed_state is None else self.fixed_state

    def observe(self, state: int) -> np.ndarray:
        """The observation of a state."""
        if self.observation_kind == "features":
            return state_features([state])[0]
        obs = np.zeros(N_STATES, dtype=np.float32)
        obs[state] = 1.0
        return obs

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if self.fixed_state is None:
            self._state = int(self.np_random.integers(N_STATES))
        return self.observe(self._state), {"state": self._state}

    def step(self, action):
        a = int(action_index(action, self.action_kind, self.dims)[0])
        if self.outcome is None:
            reward = float(self.np_random.random() < self.success_probability[self._state, a])
        else:
            reward = float(self.outcome(self._state, a))
        info = {"state": self._state, "action_index": a}
        return self.observe(self._state), reward, True, False, info
