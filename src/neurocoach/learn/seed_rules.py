"""Seed 000's own automaton (:class:`~neurocoach.learn.automaton.LearningAutomaton`) as a
batch learner, so the comparison runs the closed loop's code, not a copy of it.

The seed's rules are P-model automata: they take a success or a failure, so they always
take the decoded bit (seed 000 has no noise correction); the surrogate and posterior
rewards go to the other learners. Selection is the closed loop's roulette wheel
(``selection="exact"``: each action with its probability) and planning is the closed
loop's: the highest probability, ties to the lowest action index, over all actions
(on the throw grid every action can be enacted; on the junction cells an unvisited
cell is enacted as its centre, see :mod:`neurocoach.learn.throw_actions`).
"""

from __future__ import annotations

import numpy as np

from neurocoach._validate import InputError, check_int
from neurocoach.learn.automaton import LearningAutomaton
from neurocoach.learn.noisy_rewards import check_observed

__all__ = ["SeedAutomatonLearner", "DenseSeedAutomaton"]


class SeedAutomatonLearner:
    """Batch wrapper of :class:`LearningAutomaton`.

    Parameters
    ----------
    n_states, n_actions : int
        SAPM size (the junction space: ``2**18``).
    rule : str
        ``"paper"``, ``"paper-mended"`` or ``"normalised"``.
    **kwargs
        Passed to :class:`LearningAutomaton` (``alpha``, ``reward``, ``penalty``).
    """

    def __init__(self, n_states: int, n_actions: int, *, rule: str = "normalised",
                 **kwargs) -> None:
        self.automaton = LearningAutomaton(n_states, n_actions, rule=rule, **kwargs)
        self.n_states = self.automaton.n_states
        self.n_actions = self.automaton.n_actions
        self.rule = rule

    def select(self, states, rng: np.random.Generator) -> np.ndarray:
        return np.array([self.automaton.select(int(s), rng) for s in states], dtype=np.int64)

    def update(self, states, actions, observed, rng: np.random.Generator | None = None) -> None:
        obs = check_observed(observed, len(states))
        if len(actions) != len(states):
            raise InputError(f"actions must be {len(states)} ints; got {len(actions)}.")
        for s, a, o in zip(states, actions, obs):
            self.automaton.update(check_int("state", int(s)), int(a), bool(o))

    def plan(self, rng: np.random.Generator | None = None) -> np.ndarray:
        return np.array([self.automaton.best(s) for s in range(self.n_states)], dtype=np.int64)

    def action_probabilities(self) -> np.ndarray:
        """The SAPM, shape (n_states, n_actions) (dense: use on small action spaces)."""
        return self.automaton.probabilities

    def __repr__(self) -> str:
        return f"SeedAutomatonLearner({self.automaton!r})"


class DenseSeedAutomaton:
    """Seed 000's three rules on dense rows, vectorised over a batch of states.

    The same formulas as :class:`LearningAutomaton` (``"paper"``, ``"paper-mended"``,
    ``"normalised"``; see :mod:`neurocoach.learn.automaton`), written out densely so
    thousands of rows step at once on small action spaces (the throw grid); the tests
    check it against :class:`LearningAutomaton` update by update. Selection draws each
    action with its probability (rows normalised by their sum, the ``"exact"`` wheel);
    planning is by the highest probability, ties to the lowest index, as
    :meth:`LearningAutomaton.best`.

    Parameters
    ----------
    n_states, n_actions : int
    rule : {"normalised", "paper", "paper-mended"}
    alpha, reward, penalty : float
        Seed 000: 0.05, +0.01, -0.01.
    """

    def __init__(self, n_states: int, n_actions: int, *, rule: str = "normalised",
                 alpha: float = 0.05, reward: float = 0.01, penalty: float = -0.01) -> None:
        # LearningAutomaton validates every argument the same way
        check = LearningAutomaton(1, n_actions, rule=rule, alpha=alpha, reward=reward,
                                  penalty=penalty)
        self.n_states = check_int("n_states", n_states, min_value=1)
        self.n_actions = check.n_actions
        self.rule, self.alpha, self.reward, self.penalty = rule, alpha, reward, penalty
        self.probabilities_ = np.full((self.n_states, self.n_actions), 1.0 / self.n_actions)

    def select(self, states, rng: np.random.Generator) -> np.ndarray:
        p = self.probabilities_[np.asarray(states)]
        cumulative = np.cumsum(p, axis=1)
        u = rng.random(len(p)) * cumulative[:, -1]
        return np.minimum(np.sum(cumulative <= u[:, None], axis=1), self.n_actions - 1)

    def update(self, states, actions, observed, rng: np.random.Generator | None = None) -> None:
        states = np.asarray(states, dtype=np.int64)
        actions = np.asarray(actions, dtype=np.int64)
        if actions.shape != states.shape or np.any((actions < 0) | (actions >= self.n_actions)):
            raise InputError(f"actions must be {len(states)} ints in [0, {self.n_actions - 1}].")
        success = check_observed(observed, len(states))
        p = self.probabilities_[states]
        j = (np.arange(len(states)), actions)
        m1 = self.n_actions - 1
        a = self.alpha
        if self.rule == "normalised":
            step = np.where(success, a * self.reward, a * self.penalty)[:, None]
            new = p - step / m1
            new[j] = p[j] + step[:, 0]
            new = np.maximum(new, 0.0)
            total = new.sum(axis=1, keepdims=True)
            new = np.where(total > 0, new / np.where(total > 0, total, 1.0), 1.0 / self.n_actions)
        else:
            sig = lambda x: 1.0 / (1.0 + np.exp(-x))  # noqa: E731
            win = sig(p - a * self.reward / m1)
            win[j] = sig(p[j] + a * self.reward)
            chosen = sig(p[j] + a * self.penalty)
            spread = a * abs(self.penalty) / m1
            if self.rule == "paper":
                lose = np.repeat(sig(chosen + spread)[:, None], self.n_actions, axis=1)
            else:
                lose = sig(p + spread)
            lose[j] = chosen
            new = np.where(success[:, None], win, lose)
        self.probabilities_[states] = new

    def plan(self, rng: np.random.Generator | None = None) -> np.ndarray:
        return np.argmax(self.probabilities_, axis=1)

    def action_probabilities(self) -> np.ndarray:
        return self.probabilities_.copy()

    def __repr__(self) -> str:
        return (f"DenseSeedAutomaton(n_states={self.n_states}, n_actions={self.n_actions}, "
                f"rule={self.rule!r})")
