"""A factored automaton: one automaton per action dimension, a team with one payoff.

Seed 000's actions are products: 18 junction coordinates with 2 intervals each
(2**18 cells), or, in the throw grid of :mod:`neurocoach.learn.throw_actions`, launch
elevation x aim offset along the line of sight x aim offset across it. A flat automaton
must try a cell to learn anything about it, and 2**18 cells cannot be tried in the
seed's 500 trials per state. The factored automaton keeps one small automaton per
dimension ``d`` (``n_d`` levels) and state; each draws its level independently, the
joint action is their mixed-radix index (the first dimension most significant, as
:class:`~neurocoach.learn.quantise.ActionQuantiser` numbers cells), and every member
learns from the same decoded outcome. This is a *team* of automata playing an identical
payoff game (Thathachar & Sastry 2004, *Networks of Learning Automata*, ch. 2): with
L_R-I members and a small step the team converges to a local optimum of the expected
payoff over the product space, the global one when the payoff is separable (each
dimension's best level does not depend on the others), which is what one automaton per
dimension can learn with ``sum_d n_d`` parameters instead of ``prod_d n_d``.

Members (``scheme``)
    ``"lri"``: L_R-I (:func:`~neurocoach.learn.linear_automata.lri_step`) on the
    per-trial reward. ``"pursuit"``: each member pursues the level with the best
    *marginal* estimate: the reward model's estimate from that level's trials and decoded
    successes, pooled over whatever the other members chose.

Rewards: per-trial rewards come from the reward model with each level's own counts (for
the posterior model, the posterior mean of that level's marginal success rate).

Cost: an update touches ``sum_d n_d`` numbers per state (36 for the 18 binary junction
dimensions), independent of the ``prod_d n_d`` joint cells. Convergence criterion:
every member's largest probability is at least ``1 - tolerance``.
"""

from __future__ import annotations

import numpy as np

from neurocoach._validate import InputError, check_float, check_int, check_option
from neurocoach.learn._common import check_state_batch, random_argmax
from neurocoach.learn.linear_automata import lri_step
from neurocoach.learn.noisy_rewards import RawReward, RewardModel, check_observed

__all__ = ["MEMBER_SCHEMES", "FactoredAutomaton"]

MEMBER_SCHEMES = ("lri", "pursuit")


class FactoredAutomaton:
    """One automaton per action dimension and state, learning as a team.

    Parameters
    ----------
    n_states : int
        Number of states.
    dims : sequence of int
        Levels of each action dimension (each at least 2); ``n_actions = prod(dims)``.
    scheme : {"lri", "pursuit"}, default "lri"
        The members' rule.
    rate : float, default 0.1
        The members' step (L_R-I ``a`` or pursuit rate).
    reward : RewardModel, optional
        Default: the decoded bit.
    tolerance : float, default 0.05
        Convergence criterion.

    Attributes
    ----------
    probabilities_ : ndarray of shape (n_states, n_dims, max(dims))
        Each member's probabilities; levels beyond a dimension's ``n_d`` hold 0.
    counts_, successes_ : ndarray of int, shape (n_states, n_dims, max(dims))
        Trials and decoded successes of each level.
    """

    def __init__(self, n_states: int, dims, *, scheme: str = "lri", rate: float = 0.1,
                 reward: RewardModel | None = None, tolerance: float = 0.05) -> None:
        self.n_states = check_int("n_states", n_states, min_value=1)
        dims = tuple(int(check_int("dims[i]", d, min_value=2)) for d in dims)
        if not dims:
            raise InputError("dims must name at least one dimension; got ().")
        self.dims = dims
        self.n_dims = len(dims)
        self.n_actions = int(np.prod(dims, dtype=object))
        if self.n_actions >= 2**62:
            raise InputError(f"prod(dims) must be below 2**62; got {self.n_actions}.")
        self.scheme = check_option("scheme", scheme, MEMBER_SCHEMES)
        self.rate = check_float("rate", rate, min_value=0.0, max_value=1.0, min_inclusive=False)
        self.tolerance = check_float("tolerance", tolerance, min_value=0.0, max_value=1.0)
        if reward is None:
            reward = RawReward()
        if not isinstance(reward, RewardModel):
            raise InputError(f"reward must be a RewardModel; got {reward!r}.")
        self.reward = reward
        width = max(dims)
        self._valid = np.arange(width)[None, :] < np.asarray(dims)[:, None]  # (D, width)
        self.probabilities_ = np.where(self._valid, 1.0 / np.asarray(dims)[:, None], 0.0)
        self.probabilities_ = np.broadcast_to(
            self.probabilities_, (self.n_states, self.n_dims, width)).copy()
        self.counts_ = np.zeros((self.n_states, self.n_dims, width), dtype=np.int64)
        self.successes_ = np.zeros_like(self.counts_)
        self._dim_index = np.arange(self.n_dims)
        self._dims = np.asarray(dims, dtype=np.int64)
        self._last_level = self._dims - 1
        self._radix = np.array([int(np.prod(dims[d + 1:], dtype=object)) for d in range(len(dims))],
                               dtype=np.int64)

    # ----------------------------------------------------------------- indices
    def joint_index(self, levels: np.ndarray) -> np.ndarray:
        """Mixed-radix action index of levels of shape (n, n_dims), shape (n,)."""
        return np.asarray(levels, dtype=np.int64) @ self._radix

    def levels(self, actions) -> np.ndarray:
        """Levels of each dimension of joint actions (n,), shape (n, n_dims)."""
        a = np.atleast_1d(np.asarray(actions, dtype=np.int64))
        return (a[:, None] // self._radix) % self._dims

    def _check_states(self, states) -> np.ndarray:
        s = np.asarray(states)
        # the common case, one valid state, without the batch checks' reductions
        if s.shape == (1,) and s.dtype.kind in "iu" and 0 <= s[0] < self.n_states:
            return s.astype(np.int64, copy=False)
        return check_state_batch(states, self.n_states)

    # --------------------------------------------------------------------- API
    def select(self, states, rng: np.random.Generator) -> np.ndarray:
        """Draw every member's level; return the joint actions, shape (n,)."""
        s = self._check_states(states)
        p = self.probabilities_[s]  # (n, D, W)
        cumulative = np.cumsum(p, axis=2)
        u = rng.random(p.shape[:2]) * cumulative[:, :, -1]
        levels = (cumulative <= u[:, :, None]).sum(axis=2)
        np.minimum(levels, self._last_level, out=levels)
        return levels @ self._radix

    def update(self, states, actions, observed, rng: np.random.Generator | None = None) -> None:
        """Every member of each state learns from the decoded outcome of the joint action."""
        s = self._check_states(states)
        a = np.atleast_1d(np.asarray(actions))
        if a.shape != s.shape or a.dtype.kind not in "iu":
            raise InputError(f"actions must be {len(s)} ints; got {actions!r}.")
        if (a.min() < 0 or a.max() >= self.n_actions) if len(a) != 1 else not (
                0 <= a[0] < self.n_actions):
            bad = a[(a < 0) | (a >= self.n_actions)][0]
            raise InputError(f"actions must lie in [0, {self.n_actions - 1}]; got {bad}.")
        obs = check_observed(observed, len(s))
        n, d, w = len(s), self.n_dims, self.probabilities_.shape[2]
        levels = ((a[:, None] // self._radix) % self._dims).ravel()  # (n * D,)
        member = (s[:, None] * d + self._dim_index).ravel()  # (n * D,) members, state-major
        cell = member * w + levels  # each member's chosen level, in the flat arrays
        counts = self.counts_.reshape(-1)
        successes = self.successes_.reshape(-1)
        counts[cell] += 1
        obs_members = np.repeat(obs, d)
        successes[cell] += obs_members
        p = self.probabilities_.reshape(-1, w)
        if self.scheme == "lri":
            if self.reward.needs_counts:
                beta = self.reward.rewards(obs_members, counts[cell], successes[cell])
            else:
                beta = self.reward.rewards(obs_members, None, None)
            p[member] = lri_step(p[member], levels, np.asarray(beta, dtype=float), self.rate)
        else:
            est = self.reward.mean(self.counts_.reshape(-1, w)[member],
                                   self.successes_.reshape(-1, w)[member])
            est = np.where(np.tile(self._valid, (n, 1)), est, -np.inf)
            best = random_argmax(est, rng)
            new = (1.0 - self.rate) * p[member]
            new[np.arange(len(new)), best] += self.rate
            p[member] = new
        # levels past a dimension's n_d hold 0 and stay 0: both rules scale them and
        # only ever add to a valid level

    def plan(self, rng: np.random.Generator | None) -> np.ndarray:
        """Each member's most probable level, joined; shape (n_states,)."""
        p = np.where(self._valid, self.probabilities_, -np.inf)
        best = random_argmax(p.reshape(self.n_states * self.n_dims, -1), rng)
        return self.joint_index(best.reshape(self.n_states, self.n_dims))

    def converged(self) -> np.ndarray:
        """Whether every member of each state has ``max P >= 1 - tolerance``, (n_states,)."""
        return np.all(self.probabilities_.max(axis=2) >= 1.0 - self.tolerance, axis=1)

    def action_probability(self, states, actions) -> np.ndarray:
        """The joint probability of given actions: the product of the members', (n,)."""
        s = self._check_states(states)
        lv = self.levels(actions)
        p = self.probabilities_[s[:, None], np.arange(self.n_dims)[None, :], lv]
        return np.prod(p, axis=1)

    def __repr__(self) -> str:
        return (f"FactoredAutomaton(n_states={self.n_states}, dims={self.dims}, "
                f"scheme={self.scheme!r}, rate={self.rate}, reward={self.reward!r})")
