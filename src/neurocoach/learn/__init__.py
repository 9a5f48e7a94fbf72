"""Learners: seed 000's learning automaton over the SAPM, and action quantisation.

``learn`` never imports ``eeg``: learners see rewards, states and action indices only.
"""

from neurocoach.learn.automaton import LearningAutomaton
from neurocoach.learn.quantise import ActionQuantiser

__all__ = ["ActionQuantiser", "LearningAutomaton"]
