"""Tabular Q-learning and two double-estimator variants, with epsilon-greedy behaviour.

``QLearning`` (Watkins & Dayan 1992)
    ``Q(s, a) <- Q(s, a) + alpha (r + gamma max_a' Q(s', a') - Q(s, a))``.
``DoubleQLearning`` (van Hasselt 2010, "Double Q-learning", NeurIPS)
    Two tables; each trial updates one of them, chosen by a fair coin, toward
    ``r + gamma Q_B(s', argmax_a' Q_A(s', a'))`` (A updated, B evaluates), so the
    action that looks best is valued by an independent estimate. Behaviour and plan use
    ``Q_A + Q_B``. This is the seed's "DQL1".
``MaxminQLearning`` with two tables
    (Lan, Pan, Fyshe & White 2020, "Maxmin Q-learning: controlling the estimation bias
    of Q-learning", ICLR.) ``Q_min = min(Q_1, Q_2)``; each trial updates one table,
    chosen at random, toward
    ``r + gamma max_a' Q_min(s', a')``; behaviour and plan use ``Q_min``. With two
    tables it is the tabular form of the clipped double Q-learning of Fujimoto, van Hoof
    & Meger (2018, TD3): the minimum of two estimates replaces the maximum's upward bias
    by a downward one. This is our second double-estimator variant ("DQL2"); seed 000
    cites two double Q-learning papers without saying more.

Step size: a constant ``learning_rate``, or ``1 / n(s, a) ** step_exponent`` when
``step_exponent`` is given (van Hasselt 2010 uses 0.8 in his roulette experiment;
Even-Dar & Mansour 2003 show exponents in (0.5, 1] converge), with ``n(s, a)`` counting
the updates of that table's cell.

In the ring-throw comparison every throw ends its episode (the next state is set by
the experimenter, not by the throw), so ``next_states`` is None and the target is the
reward alone: there is no maximum in the target and hence no maximisation bias for the
double estimators to remove. They still differ there in *which data* each estimate sees
(half the trials each) and in planning (sum versus minimum of two half-sample estimates,
the minimum favouring actions tried more). Their bias correction shows on multi-step
problems such as van Hasselt's roulette (see the tests).

Greedy ties are broken at random; untried cells hold ``initial`` (default 0).
"""

from __future__ import annotations

import numpy as np

from neurocoach._validate import InputError, check_float
from neurocoach.learn._common import BatchLearner, random_argmax
from neurocoach.learn.noisy_rewards import RewardModel

__all__ = ["QLearning", "DoubleQLearning", "MaxminQLearning"]


class QLearning(BatchLearner):
    """Tabular Q-learning with epsilon-greedy behaviour.

    Parameters
    ----------
    n_states, n_actions : int
        Table size.
    learning_rate : float, default 0.1
        Constant step ``alpha`` in (0, 1] (ignored when ``step_exponent`` is given).
    epsilon : float, default 0.1
        Probability of a uniformly random action.
    discount : float, default 0.0
        ``gamma`` in [0, 1]; used only when ``next_states`` are given.
    initial : float, default 0.0
        Value of every cell before any update.
    step_exponent : float, optional
        Use ``alpha = n(s, a) ** -step_exponent`` (in (0.5, 1]).
    reward : RewardModel, optional
        Turns decoded outcomes into rewards; default the decoded bit.

    Attributes
    ----------
    q_ : ndarray of shape (n_states, n_actions)
    """

    n_tables = 1
    needs_counts = False

    def __init__(self, n_states: int, n_actions: int, *, learning_rate: float = 0.1,
                 epsilon: float = 0.1, discount: float = 0.0, initial: float = 0.0,
                 step_exponent: float | None = None, reward: RewardModel | None = None) -> None:
        super().__init__(n_states, n_actions, reward)
        self.learning_rate = check_float("learning_rate", learning_rate, min_value=0.0,
                                         max_value=1.0, min_inclusive=False)
        self.epsilon = check_float("epsilon", epsilon, min_value=0.0, max_value=1.0)
        self.discount = check_float("discount", discount, min_value=0.0, max_value=1.0)
        self.initial = check_float("initial", initial)
        self.step_exponent = None if step_exponent is None else check_float(
            "step_exponent", step_exponent, min_value=0.5, max_value=1.0, min_inclusive=False)
        shape = (self.n_tables, self.n_states, self.n_actions)
        self.tables_ = np.full(shape, self.initial)
        self.updates_ = np.zeros(shape, dtype=np.int64)

    @property
    def q_(self) -> np.ndarray:
        """The table behaviour and planning use, shape (n_states, n_actions)."""
        return self.tables_[0]

    def _behaviour_values(self, states) -> np.ndarray:
        return self.q_[states]

    # --------------------------------------------------------------- behaviour
    def select(self, states, rng: np.random.Generator) -> np.ndarray:
        """Epsilon-greedy on the behaviour values, ties at random, shape (n,)."""
        s = self._check_states(states)
        greedy = random_argmax(self._behaviour_values(s), rng)
        explore = rng.random(len(s)) < self.epsilon
        return np.where(explore, rng.integers(self.n_actions, size=len(s)), greedy)

    def plan(self, rng: np.random.Generator | None) -> np.ndarray:
        return random_argmax(self._behaviour_values(np.arange(self.n_states)), rng)

    def greedy_probability(self, states, actions) -> np.ndarray:
        """Probability that :meth:`select` picks ``actions`` in ``states``, shape (n,)."""
        s = self._check_states(states)
        a = self._check_actions(actions, len(s))
        v = self._behaviour_values(s)
        top = v == v.max(axis=1, keepdims=True)
        share = top[np.arange(len(s)), a] / top.sum(axis=1)
        return (1.0 - self.epsilon) * share + self.epsilon / self.n_actions

    # ---------------------------------------------------------------- learning
    def _learn(self, states, actions, rewards, rng) -> None:
        self.learn_transitions(states, actions, rewards, rng=rng)

    def learn_transitions(self, states, actions, rewards, next_states=None, terminal=None,
                          rng: np.random.Generator | None = None) -> None:
        """One TD update per transition (the states of a batch are distinct).

        Parameters
        ----------
        states, actions : ndarray of int, shape (n,)
        rewards : ndarray of float, shape (n,)
            Finite rewards.
        next_states : ndarray of int, shape (n,), optional
            Where each transition led; None ends every episode (target = reward).
        terminal : ndarray of bool, shape (n,), optional
            Transitions that ended the episode (their target is the reward).
        rng : numpy.random.Generator, optional
            Needed by the double estimators (which table to update).
        """
        s = self._check_states(states)
        a = self._check_actions(actions, len(s))
        r = np.asarray(rewards, dtype=float)
        if r.shape != s.shape or not np.all(np.isfinite(r)):
            raise InputError(f"rewards must be {len(s)} finite numbers; got {rewards!r}.")
        if next_states is None:
            nxt, cont = None, np.zeros(len(s), dtype=bool)
        else:
            nxt = np.asarray(next_states, dtype=np.int64)
            if nxt.shape != s.shape or np.any((nxt < 0) | (nxt >= self.n_states)):
                raise InputError(f"next_states must be {len(s)} states in "
                                 f"[0, {self.n_states - 1}].")
            cont = np.ones(len(s), dtype=bool) if terminal is None else ~np.asarray(
                terminal, dtype=bool)
        table = self._tables_to_update(len(s), rng)
        bootstrap = np.zeros(len(s))
        if nxt is not None and self.discount > 0 and np.any(cont):
            bootstrap[cont] = self._bootstrap(nxt[cont], table[cont])
        target = r + self.discount * bootstrap
        self.updates_[table, s, a] += 1
        if self.step_exponent is None:
            alpha = self.learning_rate
        else:
            alpha = self.updates_[table, s, a].astype(float) ** -self.step_exponent
        q = self.tables_[table, s, a]
        self.tables_[table, s, a] = q + alpha * (target - q)

    def _tables_to_update(self, n: int, rng) -> np.ndarray:
        return np.zeros(n, dtype=np.int64)

    def _bootstrap(self, next_states, table) -> np.ndarray:
        return self.tables_[0, next_states].max(axis=1)


class DoubleQLearning(QLearning):
    """van Hasselt's (2010) Double Q-learning; same parameters as :class:`QLearning`."""

    n_tables = 2

    @property
    def q_(self) -> np.ndarray:
        return self.tables_.sum(axis=0) / 2.0

    def _behaviour_values(self, states) -> np.ndarray:
        return self.tables_[0, states] + self.tables_[1, states]

    def _tables_to_update(self, n: int, rng) -> np.ndarray:
        if rng is None:
            raise InputError("DoubleQLearning needs rng to choose the table to update.")
        return rng.integers(2, size=n)

    def _bootstrap(self, next_states, table) -> np.ndarray:
        own = self.tables_[table, next_states]
        other = self.tables_[1 - table, next_states]
        best = np.argmax(own, axis=1)
        return other[np.arange(len(best)), best]


class MaxminQLearning(QLearning):
    """Maxmin Q-learning with two tables (clipped double Q); parameters as :class:`QLearning`."""

    n_tables = 2

    @property
    def q_(self) -> np.ndarray:
        return self.tables_.min(axis=0)

    def _behaviour_values(self, states) -> np.ndarray:
        return np.minimum(self.tables_[0, states], self.tables_[1, states])

    def _tables_to_update(self, n: int, rng) -> np.ndarray:
        if rng is None:
            raise InputError("MaxminQLearning needs rng to choose the table to update.")
        return rng.integers(2, size=n)

    def _bootstrap(self, next_states, table) -> np.ndarray:
        return self.tables_[:, next_states].min(axis=0).max(axis=1)
