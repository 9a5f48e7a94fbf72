"""What the robot needs to enact an action index: the throws that fell into each cell.

The automaton learns over quantised cells, but a robot must throw a real throw. For
every visited ``(state, action)`` the library keeps running sums of the continuous throw
parameters -- joint angles ``q`` (rad, (5,)), joint velocities ``qdot`` (rad/s, (5,)),
and the ball's release position (m, (3,)) and velocity (m/s, (3,)) -- over all throws in
the cell, and separately over the throws that were rewarded (no ErrP decoded).
:meth:`ThrowLibrary.throw_for` returns the mean of the rewarded throws when the cell has
any, else the mean of all its throws; the robot retargets that mean release onto its own
arm (:mod:`neurocoach.robot.imitation`).

A never-visited cell has no parameters: the library raises ``KeyError`` for it, and
planning (:func:`plan_actions`) picks only among visited cells (``visited_only=True``),
so the robot enacts the best cell that somebody actually threw. A state no expert ever
threw in has no plan (action ``-1``); its test throws are counted as failures.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from neurocoach.learn.automaton import LearningAutomaton
from neurocoach.people.throw_parameters import ThrowParameters

__all__ = ["ThrowLibrary", "ThrowParameters", "plan_actions"]


_N_PARAMS = 16  # q (5), qdot (5), release position (3), release velocity (3)


@dataclass
class _CellSums:
    n_all: int = 0
    sum_all: np.ndarray = field(default_factory=lambda: np.zeros(_N_PARAMS))
    n_rewarded: int = 0
    sum_rewarded: np.ndarray = field(default_factory=lambda: np.zeros(_N_PARAMS))


class ThrowLibrary:
    """Mean continuous throw parameters per visited (state, action) cell."""

    def __init__(self) -> None:
        self._cells: dict[tuple[int, int], _CellSums] = {}

    def add(self, state: int, action: int, throw: ThrowParameters, rewarded: bool) -> None:
        """Record one throw in the cell ``(state, action)``."""
        cell = self._cells.setdefault((int(state), int(action)), _CellSums())
        params = np.concatenate([np.asarray(throw.q, float), np.asarray(throw.qdot, float),
                                 np.asarray(throw.release_position_m, float),
                                 np.asarray(throw.release_velocity_mps, float)])
        cell.n_all += 1
        cell.sum_all += params
        if rewarded:
            cell.n_rewarded += 1
            cell.sum_rewarded += params

    def __contains__(self, key: tuple[int, int]) -> bool:
        return (int(key[0]), int(key[1])) in self._cells

    def __len__(self) -> int:
        return len(self._cells)

    def throw_for(self, state: int, action: int) -> ThrowParameters:
        """Return the mean throw to enact ``action`` in ``state``."""
        cell = self._cells[(int(state), int(action))]
        if cell.n_rewarded:
            mean = cell.sum_rewarded / cell.n_rewarded
        else:
            mean = cell.sum_all / cell.n_all
        return ThrowParameters(mean[:5], mean[5:10], mean[10:13], mean[13:16])

    def counts(self, state: int, action: int) -> tuple[int, int]:
        """Return ``(n_throws, n_rewarded)`` of a cell (zeros when never visited)."""
        cell = self._cells.get((int(state), int(action)))
        return (0, 0) if cell is None else (cell.n_all, cell.n_rewarded)


def plan_actions(automaton: LearningAutomaton, by: str = "probability") -> np.ndarray:
    """Return the planned action of every state, shape (n_states,), ``-1`` if none.

    Planning is by the highest probability (seed 000, section II.D) or the highest
    cumulative reward (section IV.B), among visited cells only.
    """
    return np.array(
        [automaton.best(s, by=by, visited_only=True) for s in range(automaton.n_states)]
    )
