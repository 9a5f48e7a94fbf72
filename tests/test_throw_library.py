"""The throw library turns a planned cell into a real throw; planning skips unvisited cells."""

import numpy as np
import pytest

from neurocoach.learn.automaton import LearningAutomaton
from neurocoach.learn.throw_library import ThrowLibrary, ThrowParameters, plan_actions


def params(value):
    return ThrowParameters(np.full(5, value), np.full(5, 2 * value), np.full(3, 3 * value),
                           np.full(3, 4 * value))


def test_rewarded_throws_are_preferred_and_averaged():
    library = ThrowLibrary()
    library.add(0, 7, params(1.0), rewarded=True)
    library.add(0, 7, params(3.0), rewarded=True)
    library.add(0, 7, params(100.0), rewarded=False)
    mean = library.throw_for(0, 7)
    np.testing.assert_allclose(mean.q, 2.0)
    np.testing.assert_allclose(mean.release_velocity_mps, 8.0)
    assert library.counts(0, 7) == (3, 2)


def test_a_cell_without_rewarded_throws_falls_back_to_all_its_throws():
    library = ThrowLibrary()
    library.add(1, 2, params(1.0), rewarded=False)
    library.add(1, 2, params(2.0), rewarded=False)
    np.testing.assert_allclose(library.throw_for(1, 2).qdot, 3.0)


def test_a_never_visited_cell_has_no_throw():
    with pytest.raises(KeyError):
        ThrowLibrary().throw_for(0, 0)


def test_plan_picks_visited_cells_only_and_marks_unthrown_states():
    automaton = LearningAutomaton(3, 16)
    automaton.update(0, 5, False)  # below every untouched cell, but the only visited one
    automaton.update(1, 9, True)
    automaton.update(1, 3, True)
    automaton.update(1, 3, True)
    plan = plan_actions(automaton)
    assert plan.tolist() == [5, 3, -1]
    assert plan_actions(automaton, by="reward").tolist() == [5, 3, -1]
