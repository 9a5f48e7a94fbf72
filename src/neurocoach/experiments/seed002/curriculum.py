"""A curriculum from stage 2 to stage 3: the jack's spawn region widens over training.

Issue 23's third ablation. A run of ``ddpg_her_curriculum`` trains on stage 3's
environment with :attr:`PrecisionBallEnv.jack_spread
<neurocoach.world.precision_ball.env.PrecisionBallEnv>` at 0, which is stage 2 (the jack
within reach), so the policy the run starts from is its own stage-2 policy; between the
two fractions ``jack_spread_widen = (start, end)`` of its steps the spread rises linearly
to 1, v0's whole court, where it stays. Evaluation and test episodes always play v0.

The schedule is a function of the run's step count, so a resumed run picks it up where it
stopped. The spread is set at the start of each rollout (Baselines' cycle: one episode per
environment); an environment resets inside the step that ends its episode, so each new
value reaches the episodes of the next cycle, one cycle (160 steps) behind the count. A
resumed run builds its environments at the count's value, so its first cycle is one
ahead of the uninterrupted run's (whose episodes it does not replay anyway: a resume
draws fresh ones).
"""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback

from neurocoach._validate import InputError

__all__ = ["JackSpreadSchedule", "jack_spread_at"]


def jack_spread_at(timesteps: int, total_timesteps: int, widen: tuple[float, float]) -> float:
    """The jack's spread after ``timesteps`` of ``total_timesteps``.

    Parameters
    ----------
    timesteps, total_timesteps : int
    widen : (float, float)
        Fractions of the run, ``0 <= start < end <= 1``: 0 before ``start``, 1 after
        ``end``, linear between.
    """
    start, end = (float(v) for v in widen)
    if not 0.0 <= start < end <= 1.0:
        raise InputError(f"jack_spread_widen must be two fractions 0 <= start < end <= 1; "
                         f"got {tuple(widen)!r}.", parameter="jack_spread_widen")
    done = float(timesteps) / float(total_timesteps)
    return float(min(1.0, max(0.0, (done - start) / (end - start))))


class JackSpreadSchedule(BaseCallback):
    """Sets the training environments' ``jack_spread`` by :func:`jack_spread_at`.

    Parameters
    ----------
    total_timesteps : int
        The run's budget.
    widen : (float, float)
        See :func:`jack_spread_at`.
    """

    def __init__(self, total_timesteps: int, widen: tuple[float, float]) -> None:
        super().__init__(verbose=0)
        self.total_timesteps = int(total_timesteps)
        self.widen = (float(widen[0]), float(widen[1]))
        self.spread: float | None = None

    def _set(self) -> None:
        spread = jack_spread_at(self.num_timesteps, self.total_timesteps, self.widen)
        if spread != self.spread:
            self.training_env.env_method("set_jack_spread", spread)
            self.spread = spread

    def _on_training_start(self) -> None:
        self._set()

    def _on_rollout_start(self) -> None:
        self._set()

    def _on_step(self) -> bool:
        return True
