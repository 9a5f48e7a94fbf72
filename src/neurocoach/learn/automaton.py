"""The probabilistic learning automaton of seed 000 over a state-action probability matrix.

Seed 000 (section II.A) keeps, for each of ``n`` states, a row of ``m`` action
probabilities ``Pr(a_j | s_i)`` (the SAPM) and updates it after every throw from the
thrower's own brain signals: a reward ``r = +0.01`` when no error potential followed the
throw, a penalty ``p = -0.01`` when one did, both scaled by a learning rate
``alpha = 0.05``. This module holds three update rules, named by ``rule``:

``"paper"``
    Section II.A's algorithm exactly as printed. With ``F(x) = 1 / (1 + exp(-x))``,

    - success on ``a_j``: ``P_j <- F(P_j + alpha r)`` and
      ``P_k <- F(P_k - alpha r / (m - 1))`` for every ``k != j``;
    - failure on ``a_j``: ``P_j <- F(P_j + alpha p)`` and
      ``P_k <- F(P_j + alpha |p| / (m - 1))`` for every ``k != j`` -- the printed index is
      ``j``, so every other action is set from the chosen one. The lines are applied in
      printed order, so the second line reads the ``P_j`` the first line just wrote.

    Every update passes the whole row through the sigmoid, so after a few updates every
    cell sits near the fixed point of ``x = F(x)`` (about 0.659) whatever the outcomes,
    the row sums to about ``0.659 m``, and what was learnt is lost (see the tests).
``"paper-mended"``
    The same, with the failure line's index read as ``k``:
    ``P_k <- F(P_k + alpha |p| / (m - 1))``. It still does not keep a distribution.
``"normalised"`` (the default)
    The paper's increments without the sigmoid, which keep the row sum by construction,
    then a projection back onto the probability simplex:

    - success on ``a_j``: ``P_j += alpha r``, ``P_k -= alpha r / (m - 1)``;
    - failure on ``a_j``: ``P_j += alpha p`` (``p < 0``), ``P_k += alpha |p| / (m - 1)``;
    - then ``P <- max(P, 0) / sum(max(P, 0))``.

    This is a linear reward-penalty scheme with constant (additive) steps in place of
    the proportional steps of the classical L_R-P automaton
    (``P_j <- P_j + a (1 - P_j)``, ``P_k <- (1 - a) P_k`` on reward;
    ``P_j <- (1 - b) P_j``, ``P_k <- b / (m - 1) + (1 - b) P_k`` on penalty): both move
    ``P_j`` up on reward and down on penalty and spread the opposite change over the other
    actions so that the row still sums to one. Constant steps need the clip at zero; the
    classical rule never leaves the simplex but its steps vanish as ``P_j -> 0``.

The automaton also keeps the cumulative reward ``R(s, a)`` of equations (1)-(2),
``R <- F(R + alpha r)`` on success and ``R <- F(R + alpha p)`` on failure, updated only in
the chosen cell. The seed gives no initial value; we start from ``R = 0`` so an untouched
cell is below every touched one. Section IV.B plans by "the highest reward", section
II.D by the highest probability: :meth:`LearningAutomaton.best` offers both, by name.

Storage: a dense ``36 x 2**18`` float64 matrix is 75 MB, and every rule here treats all
untouched actions of a row alike, so a row is stored as one shared value for untouched
actions plus explicit values for the actions that were ever updated. The trial log in the
run store is the source of truth; :meth:`LearningAutomaton.state_dict` snapshots are a
speed-up for resuming.

No maintained library implements these automata, so the module is written by hand.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from neurocoach._validate import InputError, check_float, check_int, check_option

logger = logging.getLogger(__name__)

RULES = ("normalised", "paper", "paper-mended")
SELECTIONS = ("exact", "paper")
PLANNING = ("probability", "reward")


def sigmoid(x: np.ndarray | float) -> np.ndarray | float:
    """Return the logistic function ``1 / (1 + exp(-x))`` of seed 000's equation (2)."""
    return 1.0 / (1.0 + np.exp(-np.asarray(x, dtype=float)))


class _SparseRow:
    """One row of values: a shared value for untouched columns, explicit ones for the rest."""

    __slots__ = ("shared", "keys", "values", "_index")

    def __init__(self, shared: float) -> None:
        self.shared = float(shared)
        self.keys = np.empty(0, dtype=np.int64)
        self.values = np.empty(0, dtype=float)
        self._index: dict[int, int] = {}

    def position(self, column: int) -> int:
        """Return where ``column`` is held explicitly, adding it with the shared value."""
        pos = self._index.get(column)
        if pos is None:
            pos = len(self.keys)
            self._index[column] = pos
            self.keys = np.append(self.keys, column)
            self.values = np.append(self.values, self.shared)
        return pos

    def get(self, column: int) -> float:
        pos = self._index.get(column)
        return self.shared if pos is None else float(self.values[pos])

    def total(self, n_columns: int) -> float:
        return self.shared * (n_columns - len(self.keys)) + float(self.values.sum())

    def dense(self, n_columns: int) -> np.ndarray:
        row = np.full(n_columns, self.shared)
        row[self.keys] = self.values
        return row

    def copy(self) -> _SparseRow:
        new = _SparseRow(self.shared)
        new.keys = self.keys.copy()
        new.values = self.values.copy()
        new._index = dict(self._index)
        return new


class LearningAutomaton:
    """Seed 000's probabilistic learning automaton over a state-action probability matrix.

    Parameters
    ----------
    n_states : int
        Number of states (seed 000: 36).
    n_actions : int
        Number of actions per state (seed 000: 2**18).
    rule : {"normalised", "paper", "paper-mended"}, default "normalised"
        The update rule; see the module docstring for each formula.
    alpha : float, default 0.05
        Learning rate in [0, 1] (seed 000: 0.05).
    reward : float, default 0.01
        The reward ``r(s, a)`` in (0, 1) given on success (seed 000: +0.01).
    penalty : float, default -0.01
        The penalty ``p(s, a)`` in (-1, 0) given on failure (seed 000: -0.01).
    selection : {"exact", "paper"}, default "exact"
        The roulette wheel of :meth:`select`. ``"exact"`` draws each action with exactly
        its probability (rows that do not sum to one are normalised). ``"paper"`` is
        section II.B as printed: probabilities sorted ascending (ties by action index),
        cumulative sums ``c_j``, a uniform ``r`` in [0, 1), and action ``j`` chosen when
        ``c_j < r < c_{j+1}`` -- which gives action ``j`` the probability of the next
        sorted action, and is undefined for ``r <= c_1``: we draw ``r`` again there.
    seed : int, numpy.random.Generator or None, default None
        Source of :meth:`select`'s draws when it is not given a generator.

    Attributes
    ----------
    probabilities : ndarray of shape (n_states, n_actions)
        The SAPM, materialised on demand (75 MB for 36 x 2**18).
    """

    def __init__(
        self,
        n_states: int,
        n_actions: int,
        *,
        rule: str = "normalised",
        alpha: float = 0.05,
        reward: float = 0.01,
        penalty: float = -0.01,
        selection: str = "exact",
        seed: int | np.random.Generator | None = None,
    ) -> None:
        self.n_states = check_int("n_states", n_states, min_value=1)
        self.n_actions = check_int("n_actions", n_actions, min_value=2)
        self.rule = check_option("rule", rule, RULES)
        self.alpha = check_float("alpha", alpha, min_value=0.0, max_value=1.0)
        self.reward = check_float(
            "reward", reward, min_value=0.0, max_value=1.0, min_inclusive=False,
            max_inclusive=False,
        )
        self.penalty = check_float(
            "penalty", penalty, min_value=-1.0, max_value=0.0, min_inclusive=False,
            max_inclusive=False,
        )
        self.selection = check_option("selection", selection, SELECTIONS)
        self._rng = np.random.default_rng(seed)
        self._rows = [_SparseRow(1.0 / self.n_actions) for _ in range(self.n_states)]
        self._reward_rows = [_SparseRow(0.0) for _ in range(self.n_states)]
        self._n_updates = np.zeros(self.n_states, dtype=np.int64)

    # ------------------------------------------------------------------ reading
    @property
    def probabilities(self) -> np.ndarray:
        """The SAPM as a dense array of shape (n_states, n_actions)."""
        return np.stack([row.dense(self.n_actions) for row in self._rows])

    @property
    def cumulative_reward(self) -> np.ndarray:
        """``R(s, a)`` of equations (1)-(2), dense, of shape (n_states, n_actions)."""
        return np.stack([row.dense(self.n_actions) for row in self._reward_rows])

    def row(self, state: int) -> np.ndarray:
        """Return the probabilities of ``state``, shape (n_actions,)."""
        return self._rows[self._check_state(state)].dense(self.n_actions)

    def probability(self, state: int, action: int) -> float:
        """Return ``Pr(action | state)``."""
        return self._rows[self._check_state(state)].get(self._check_action(action))

    def row_sum(self, state: int) -> float:
        """Return the sum of ``state``'s row (1 for the normalised rule)."""
        return self._rows[self._check_state(state)].total(self.n_actions)

    def visited(self, state: int) -> np.ndarray:
        """Return the actions of ``state`` that were ever updated, ascending."""
        return np.sort(self._rows[self._check_state(state)].keys)

    def n_updates(self, state: int) -> int:
        """Return how many updates ``state`` has received."""
        return int(self._n_updates[self._check_state(state)])

    # ----------------------------------------------------------------- updating
    def update(self, state: int, action: int, success: bool) -> None:
        """Apply one reward (``success``) or penalty to ``(state, action)``."""
        state = self._check_state(state)
        action = self._check_action(action)
        row = self._rows[state]
        pos = row.position(action)
        m1 = self.n_actions - 1
        a = self.alpha
        if self.rule == "normalised":
            step = a * self.reward if success else a * self.penalty
            row.shared -= step / m1
            row.values -= step / m1
            row.values[pos] += step + step / m1
            self._project(row)
        elif success:
            chosen = sigmoid(row.values[pos] + a * self.reward)
            row.shared = float(sigmoid(row.shared - a * self.reward / m1))
            row.values = sigmoid(row.values - a * self.reward / m1)
            row.values[pos] = chosen
        else:
            chosen = float(sigmoid(row.values[pos] + a * self.penalty))
            spread = a * abs(self.penalty) / m1
            if self.rule == "paper":
                row.shared = float(sigmoid(chosen + spread))
                row.values = np.full_like(row.values, row.shared)
            else:
                row.shared = float(sigmoid(row.shared + spread))
                row.values = sigmoid(row.values + spread)
            row.values[pos] = chosen
        rrow = self._reward_rows[state]
        rpos = rrow.position(action)
        step = a * self.reward if success else a * self.penalty
        rrow.values[rpos] = sigmoid(rrow.values[rpos] + step)
        self._n_updates[state] += 1

    def _project(self, row: _SparseRow) -> None:
        """Clip ``row`` at zero and rescale it to sum to one."""
        row.shared = max(row.shared, 0.0)
        np.maximum(row.values, 0.0, out=row.values)
        total = row.total(self.n_actions)
        if total <= 0.0:  # every cell clipped: start the row again from uniform
            row.shared = 1.0 / self.n_actions
            row.values[:] = row.shared
            return
        row.shared /= total
        row.values /= total

    # ------------------------------------------------------------ choosing
    def select(self, state: int, rng: np.random.Generator | None = None) -> int:
        """Draw an action for ``state`` by the roulette wheel named by ``selection``.

        ``rng`` defaults to the automaton's own generator (see ``seed``).
        """
        state = self._check_state(state)
        rng = self._rng if rng is None else rng
        if self.selection == "exact":
            return self._select_exact(self._rows[state], rng)
        return self._select_paper(self._rows[state], rng)

    def _select_exact(self, row: _SparseRow, rng: np.random.Generator) -> int:
        n_untouched = self.n_actions - len(row.keys)
        untouched_mass = row.shared * n_untouched
        total = untouched_mass + float(row.values.sum())
        draw = rng.random() * total
        if draw < untouched_mass and n_untouched > 0:
            while True:  # uniform over untouched actions; touched ones are few
                action = int(rng.integers(self.n_actions))
                if action not in row._index:
                    return action
        cumulative = np.cumsum(row.values)
        pos = int(np.searchsorted(cumulative, draw - untouched_mass, side="right"))
        return int(row.keys[min(pos, len(row.keys) - 1)])

    def _select_paper(self, row: _SparseRow, rng: np.random.Generator) -> int:
        dense = row.dense(self.n_actions)
        order = np.argsort(dense, kind="stable")
        cumulative = np.cumsum(dense[order])
        if cumulative[0] >= 1.0:
            raise InputError(
                "selection='paper' is undefined for this row: its smallest probability "
                f"is {cumulative[0]:g} >= 1, so no r in [0, 1) exceeds c_1; "
                "use selection='exact'."
            )
        while True:
            r = rng.random()
            # c_j < r < c_{j+1} selects sorted position j (0-based: position i - 1 where
            # position i is the first whose cumulative sum exceeds r)
            i = int(np.searchsorted(cumulative, r, side="right"))
            if i == 0 or i >= len(order) or cumulative[i - 1] == r:
                continue  # r <= c_1 (undefined in the paper) or past the last interval
            return int(order[i - 1])

    def best(self, state: int, *, by: str = "probability", visited_only: bool = False) -> int:
        """Return the planned action of ``state``.

        Parameters
        ----------
        state : int
            The state index.
        by : {"probability", "reward"}, default "probability"
            Plan by the highest probability (section II.D) or the highest cumulative
            reward ``R`` (section IV.B).
        visited_only : bool, default False
            Choose only among actions that were updated at least once (what a robot
            can enact, since only those have recorded throw parameters).

        Returns
        -------
        int
            The action with the highest value; ties go to the lowest action index.
            ``-1`` when ``visited_only`` and the state was never updated.
        """
        state = self._check_state(state)
        check_option("by", by, PLANNING)
        row = self._rows[state] if by == "probability" else self._reward_rows[state]
        keys = row.keys
        if visited_only or len(keys) == self.n_actions:
            if len(keys) == 0:
                return -1
            top = row.values.max()
            return int(keys[row.values == top].min())
        untouched_best = self._lowest_untouched(row)
        if len(keys) == 0:
            return untouched_best
        top = row.values.max()
        if top > row.shared:
            return int(keys[row.values == top].min())
        if top == row.shared:
            return int(min(keys[row.values == top].min(), untouched_best))
        return untouched_best

    @staticmethod
    def _lowest_untouched(row: _SparseRow) -> int:
        taken = np.sort(row.keys)
        # first index i with taken[i] != i is the lowest untouched action
        mismatch = np.nonzero(taken != np.arange(len(taken)))[0]
        return int(mismatch[0]) if len(mismatch) else len(taken)

    # --------------------------------------------------------- combining, saving
    @classmethod
    def mean(cls, automata: Sequence[LearningAutomaton]) -> LearningAutomaton:
        """Return the cell-wise average of several automata (seed 000 averages the experts')."""
        if not automata:
            raise InputError("mean() needs at least one automaton; got none.")
        first = automata[0]
        for other in automata[1:]:
            if (other.n_states, other.n_actions) != (first.n_states, first.n_actions):
                raise InputError(
                    "automata to average must share (n_states, n_actions); got "
                    f"{(first.n_states, first.n_actions)} and "
                    f"{(other.n_states, other.n_actions)}."
                )
        out = cls(
            first.n_states, first.n_actions, rule=first.rule, alpha=first.alpha,
            reward=first.reward, penalty=first.penalty, selection=first.selection,
        )
        for table in ("_rows", "_reward_rows"):
            for s in range(first.n_states):
                rows = [getattr(a, table)[s] for a in automata]
                keys = np.unique(np.concatenate([r.keys for r in rows]))
                merged = _SparseRow(float(np.mean([r.shared for r in rows])))
                merged.keys = keys
                merged.values = np.mean(
                    [[r.get(int(k)) for k in keys] for r in rows], axis=0
                ) if len(keys) else np.empty(0)
                merged._index = {int(k): i for i, k in enumerate(keys)}
                getattr(out, table)[s] = merged
        out._n_updates = np.sum([a._n_updates for a in automata], axis=0)
        return out

    def state_dict(self) -> dict[str, np.ndarray]:
        """Return the learnt state as plain arrays (for ``numpy.savez``)."""
        out: dict[str, np.ndarray] = {
            "shape": np.array([self.n_states, self.n_actions]),
            "n_updates": self._n_updates.copy(),
        }
        for name, table in (("p", self._rows), ("r", self._reward_rows)):
            out[f"{name}_shared"] = np.array([row.shared for row in table])
            out[f"{name}_lengths"] = np.array([len(row.keys) for row in table])
            out[f"{name}_keys"] = np.concatenate([row.keys for row in table])
            out[f"{name}_values"] = np.concatenate([row.values for row in table])
        return out

    def load_state_dict(self, state: dict[str, np.ndarray]) -> LearningAutomaton:
        """Restore what :meth:`state_dict` returned; returns ``self``."""
        shape = tuple(int(v) for v in state["shape"])
        if shape != (self.n_states, self.n_actions):
            raise InputError(
                f"checkpoint shape must be {(self.n_states, self.n_actions)}; got {shape}."
            )
        self._n_updates = np.asarray(state["n_updates"], dtype=np.int64).copy()
        for name, attr in (("p", "_rows"), ("r", "_reward_rows")):
            bounds = np.concatenate([[0], np.cumsum(state[f"{name}_lengths"])])
            rows = []
            for s in range(self.n_states):
                row = _SparseRow(float(state[f"{name}_shared"][s]))
                row.keys = np.asarray(state[f"{name}_keys"][bounds[s] : bounds[s + 1]],
                                      dtype=np.int64).copy()
                row.values = np.asarray(
                    state[f"{name}_values"][bounds[s] : bounds[s + 1]], dtype=float
                ).copy()
                row._index = {int(k): i for i, k in enumerate(row.keys)}
                rows.append(row)
            setattr(self, attr, rows)
        return self

    # ------------------------------------------------------------------ checks
    def _check_state(self, state: int) -> int:
        return check_int("state", state, min_value=0, max_value=self.n_states - 1)

    def _check_action(self, action: int) -> int:
        return check_int("action", action, min_value=0, max_value=self.n_actions - 1)

    def __repr__(self) -> str:
        return (
            f"LearningAutomaton(n_states={self.n_states}, n_actions={self.n_actions}, "
            f"rule={self.rule!r}, alpha={self.alpha}, reward={self.reward}, "
            f"penalty={self.penalty}, selection={self.selection!r})"
        )
