"""What the learners' actions are as throws, and how often each one goes in.

Two action spaces, both enacted on the robot's arm (the 5-joint model of 1.75 m,
:data:`neurocoach.robot.imitation.ROBOT_ARM`) from the underarm release posture
:data:`~neurocoach.people.throwers.THROWING_POSTURE_DEG`, with the waist (trunk yaw)
turned to the box's pan, as the closed loop's robot does. Every throw is planned in the
box frame (pan 0) and turned to each box's pan, so one command serves the whole pan bin.

The throw grid (:class:`ThrowGrid`, what most learners act over)
    A throw is the release velocity that the drag-aware ballistics
    (:func:`~neurocoach.people.throwers.aim_release_velocity`) aims at a point near the
    ring centre, from a launch elevation and an aim offset: elevation
    {20, 30, ..., 70} deg x offset along the line of sight {-9, -6, ..., 9} cm x offset
    to the left {-6, -3, 0, 3, 6} cm = 6 x 7 x 5 = 210 actions per state, numbered
    mixed-radix (elevation most significant). Elevation is an expert's style (seed 000's
    experts differ in it, :mod:`neurocoach.people.throwers`); the offsets are aim errors a
    thrower must learn not to make (the opening leaves the ball centre a 6.65 cm
    margin). Under the robot's execution noise an aimed throw goes in nearly always at
    4-5 ft; an aim offset of 4 cm costs a few points at 4 ft and 35-50 points at a
    tilted 7 ft box, 8 cm or more nearly everything, and at tilted far boxes low lobs
    lose 20-30 points. A uniformly random grid action scores 0.36 of the oracle
    (``reference`` in ``compare.json``, seed 0, small size).
    The oracle (:mod:`neurocoach.learn.oracle`) searches the same three parameters
    continuously.
The junction cells (:class:`JunctionCells`, seed 000's own action space)
    The 18 junction coordinates (shoulder, elbow, wrist positions and velocities) cut
    into 2 intervals each (2**18 cells) over the range of a simulated expert panel's
    calibration throws, in the box frame. A cell is enacted as the joint motion closest
    to its centre (damped least squares from the robot's 45-degree throw,
    :func:`~neurocoach.robot.imitation.joints_from_junctions`), exactly how the closed
    loop's exploration enacts a never-visited cell
    (:func:`neurocoach.experiments.seed000.study.enact_action`). We do not replay the mean of
    earlier throws of a cell, as the closed loop does for visited cells: in the
    comparison the learner, not a person, chooses the throws, so a cell's throws are its
    centre's.

Success probabilities
    A throw of action ``a`` in state ``s`` is performed with execution noise (Gaussian on
    the joint angles, multiplicative on the joint velocities, the model of
    :func:`~neurocoach.people.throwers.enact`) at a box whose tilt and pan are drawn
    within the state's bins (:func:`~neurocoach.world.ring_throw.draw_configurations`),
    and flown by :func:`~neurocoach.world.ring_throw.simulate_throws`. Throws are
    independent, so its outcome is a Bernoulli draw with the action's success
    probability; :func:`success_rates` measures that probability on ``n_throws`` throws
    drawn from the stream keyed by ``(kind, state, action)``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from neurocoach._random import keyed_generator
from neurocoach._validate import InputError, check_float, check_int
from neurocoach.learn.quantise import ActionQuantiser
from neurocoach.people.arm import HumanArm
from neurocoach.people.throwers import (
    PANEL_JOINT_NOISE_RAD,
    PANEL_VELOCITY_NOISE_FRACTION,
    ROBOT_EXECUTION_NOISE_FRACTION,
    ROBOT_EXECUTION_NOISE_RAD,
    THROWING_POSTURE_DEG,
    aim_release_velocity,
    make_expert_panel,
)
from neurocoach.robot.imitation import ROBOT_ARM, joints_from_junctions
from neurocoach.world.ring_throw import (
    DEFAULT_GEOMETRY,
    DISTANCES_FT,
    FOOT_M,
    N_STATES,
    RingConfiguration,
    draw_configurations,
    simulate_throws,
)

logger = logging.getLogger(__name__)

__all__ = [
    "ExecutionNoise",
    "ROBOT_NOISE",
    "EXPERT_NOISE",
    "ThrowGrid",
    "state_distance_m",
    "command_throws",
    "perform",
    "fly",
    "success_rates",
    "calibration_quantiser",
    "JunctionCells",
    "JunctionTrialWorld",
    "JunctionEvaluator",
]

_CHUNK = 60_000  # throws flown per simulate_throws call


@dataclass(frozen=True)
class ExecutionNoise:
    """Execution noise of a thrower: SD of joint angles (rad) and of joint velocities (fraction)."""

    joint_rad: float
    velocity_fraction: float

    def __post_init__(self) -> None:
        check_float("joint_rad", self.joint_rad, min_value=0.0)
        check_float("velocity_fraction", self.velocity_fraction, min_value=0.0)


#: The robot's execution noise (a quarter of a median expert's).
ROBOT_NOISE = ExecutionNoise(ROBOT_EXECUTION_NOISE_RAD, ROBOT_EXECUTION_NOISE_FRACTION)
#: A median expert's motor noise.
EXPERT_NOISE = ExecutionNoise(PANEL_JOINT_NOISE_RAD, PANEL_VELOCITY_NOISE_FRACTION)


@dataclass(frozen=True)
class ThrowGrid:
    """Launch elevation x aim offsets, the discretised throw most learners act over.

    Parameters
    ----------
    elevation_deg : tuple of float
        Launch elevations above horizontal (deg).
    along_m : tuple of float
        Aim offsets from the ring centre along the line of sight, away from the thrower (m).
    left_m : tuple of float
        Aim offsets to the left of the line of sight (m).
    """

    elevation_deg: tuple[float, ...] = (20.0, 30.0, 40.0, 50.0, 60.0, 70.0)
    along_m: tuple[float, ...] = (-0.09, -0.06, -0.03, 0.0, 0.03, 0.06, 0.09)
    left_m: tuple[float, ...] = (-0.06, -0.03, 0.0, 0.03, 0.06)

    def __post_init__(self) -> None:
        for name in ("elevation_deg", "along_m", "left_m"):
            values = getattr(self, name)
            if len(values) < 2:
                raise InputError(f"{name} needs at least 2 levels; got {values!r}.")
        if min(self.elevation_deg) <= 0 or max(self.elevation_deg) >= 80:
            raise InputError(f"elevation_deg must lie in (0, 80); got {self.elevation_deg!r}.")

    @property
    def dims(self) -> tuple[int, int, int]:
        """Levels per dimension: (elevation, along, left)."""
        return (len(self.elevation_deg), len(self.along_m), len(self.left_m))

    @property
    def n_actions(self) -> int:
        return int(np.prod(self.dims))

    def parameters(self, actions) -> np.ndarray:
        """Elevation (rad), along offset (m), left offset (m) of actions (n,); shape (n, 3)."""
        a = np.atleast_1d(np.asarray(actions, dtype=np.int64))
        if np.any((a < 0) | (a >= self.n_actions)):
            raise InputError(f"actions must lie in [0, {self.n_actions - 1}].")
        e, rest = np.divmod(a, self.dims[1] * self.dims[2])
        along, left = np.divmod(rest, self.dims[2])
        return np.stack([np.radians(np.asarray(self.elevation_deg)[e]),
                         np.asarray(self.along_m)[along], np.asarray(self.left_m)[left]], axis=1)

    def to_dict(self) -> dict:
        return {"elevation_deg": list(self.elevation_deg), "along_m": list(self.along_m),
                "left_m": list(self.left_m), "n_actions": self.n_actions}


def state_distance_m(states) -> np.ndarray:
    """The box distance of each state (m), shape (n,)."""
    s = np.atleast_1d(np.asarray(states, dtype=np.int64))
    if np.any((s < 0) | (s >= N_STATES)):
        raise InputError(f"states must lie in [0, {N_STATES - 1}].")
    return np.asarray(DISTANCES_FT, dtype=float)[s // 9] * FOOT_M


def command_throws(distance_m, elevation_rad, along_m, left_m, *, arm: HumanArm = ROBOT_ARM,
                   geometry=DEFAULT_GEOMETRY) -> tuple[np.ndarray, np.ndarray]:
    """Box-frame joint commands of aimed throws (aimed to 0.1 mm at the ring height).

    Parameters
    ----------
    distance_m, elevation_rad, along_m, left_m : array-like of shape (n,)
        Box distance (m), launch elevation (rad), aim offsets along and left of the line
        of sight (m).
    arm : HumanArm, default ROBOT_ARM
    geometry : RingThrowGeometry

    Returns
    -------
    q, qdot : ndarray of shape (n, 5)
        Release posture (rad, trunk yaw 0: facing the box) and joint velocities (rad/s).
    """
    d, e, al, le = np.broadcast_arrays(*(np.atleast_1d(np.asarray(x, dtype=float))
                                         for x in (distance_m, elevation_rad, along_m, left_m)))
    n = len(d)
    q = np.zeros((n, 5))
    q[:, 1:] = np.radians(np.asarray(THROWING_POSTURE_DEG, dtype=float))
    position, _ = arm.release(q, np.zeros_like(q))
    box = RingConfiguration(d, np.zeros(n), np.zeros(n))
    velocity = aim_release_velocity(position, box, geometry, e, tolerance_m=1e-4,
                                    target_offset_m=np.stack([al, le], axis=1))
    qdot = np.einsum("nij,nj->ni", np.linalg.pinv(arm.palm_jacobian(q)), velocity)
    return q, qdot


def perform(q_box, qdot, pan_rad, z, noise: ExecutionNoise, *,
            arm: HumanArm = ROBOT_ARM) -> tuple[np.ndarray, np.ndarray]:
    """Perform box-frame commands at boxes of given pans, with given standard normals.

    The noise model of :func:`~neurocoach.people.throwers.enact`:
    ``q + joint_rad z[:, :5]`` and ``qdot (1 + velocity_fraction z[:, 5:])``.

    Parameters
    ----------
    q_box, qdot : ndarray of shape (n, 5)
        Commands (rad, rad/s), trunk yaw in the box frame.
    pan_rad : ndarray of shape (n,)
        Each box's pan; the waist adds it to the trunk yaw.
    z : ndarray of shape (n, 10)
        Standard normal draws.
    noise : ExecutionNoise

    Returns
    -------
    release_position_m, release_velocity_mps : ndarray of shape (n, 3)
        The ball's release state, world frame.
    """
    q = np.array(q_box, dtype=float)
    q[:, 0] += np.asarray(pan_rad, dtype=float)
    q = q + noise.joint_rad * z[:, :5]
    qd = np.asarray(qdot, dtype=float) * (1.0 + noise.velocity_fraction * z[:, 5:])
    return arm.release(q, qd)


def fly(q_box, qdot, box: RingConfiguration, z, noise: ExecutionNoise, *,
        arm: HumanArm = ROBOT_ARM) -> tuple[np.ndarray, np.ndarray]:
    """Perform and fly a batch of throws (in chunks): ``(success, entry_offset_m)``, each (n,)."""
    success = np.empty(len(box), dtype=bool)
    offset = np.empty(len(box))
    for lo in range(0, len(box), _CHUNK):
        sl = slice(lo, lo + _CHUNK)
        position, velocity = perform(q_box[sl], qdot[sl], box.pan_rad[sl], z[sl], noise, arm=arm)
        out = simulate_throws(position, velocity, box.subset(np.arange(len(box))[sl]))
        success[sl] = out.success
        offset[sl] = out.entry_offset_m
    return success, offset


def success_rates(q_box, qdot, states, action_ids, n_throws: int, noise: ExecutionNoise,
                  rng_seed: int, kind: int, *, arm: HumanArm = ROBOT_ARM) -> np.ndarray:
    """Measured success probability of each command in its state.

    Parameters
    ----------
    q_box, qdot : ndarray of shape (n, 5)
        Box-frame commands.
    states, action_ids : array-like of int, shape (n,)
        The state of each command and an identifier of its action; command ``i`` is
        thrown ``n_throws`` times with boxes and noise from the stream keyed
        ``(kind, states[i], action_ids[i])``, so a command's measurement does not depend
        on which others are measured with it.
    n_throws : int
        Throws per command.
    noise : ExecutionNoise
    rng_seed, kind : int
        The run's seed and the purpose of the measurement (teaching pool, evaluation...).

    Returns
    -------
    ndarray of shape (n,)
        Fraction of the throws that went in.
    """
    n_throws = check_int("n_throws", n_throws, min_value=1)
    states = np.atleast_1d(np.asarray(states, dtype=np.int64))
    ids = np.atleast_1d(np.asarray(action_ids, dtype=np.int64))
    q_box = np.atleast_2d(q_box)
    qdot = np.atleast_2d(qdot)
    if not (len(states) == len(ids) == len(q_box) == len(qdot)):
        raise InputError("q_box, qdot, states and action_ids must have one length.")
    rates = np.empty(len(states))
    per_chunk = max(1, _CHUNK // n_throws)
    for lo in range(0, len(states), per_chunk):
        idx = np.arange(lo, min(lo + per_chunk, len(states)))
        boxes, zs = [], []
        for i in idx:
            g = keyed_generator(rng_seed, kind, int(states[i]), int(ids[i]))
            boxes.append(draw_configurations(np.full(n_throws, states[i]), g))
            zs.append(g.standard_normal((n_throws, 10)))
        box = RingConfiguration(np.concatenate([b.distance_m for b in boxes]),
                                np.concatenate([b.tilt_rad for b in boxes]),
                                np.concatenate([b.pan_rad for b in boxes]))
        rep = np.repeat(idx, n_throws)
        ok, _ = fly(q_box[rep], qdot[rep], box, np.concatenate(zs), noise, arm=arm)
        rates[idx] = ok.reshape(len(idx), n_throws).mean(axis=1)
    return rates


# --------------------------------------------------------------------------- junctions


def calibration_quantiser(rng_seed: int, kind: int, *, n_experts: int = 10,
                          throws_per_expert: int = 200, bins_per_dim: int = 2) -> ActionQuantiser:
    """Seed 000's quantiser: 18 junction dimensions over an expert panel's throws.

    A panel (:func:`~neurocoach.people.throwers.make_expert_panel`) throws with its own
    style and motor noise at states drawn uniformly; each throw's 18-number action
    (:meth:`~neurocoach.people.arm.HumanArm.action_vector`) is taken in the box frame
    (turned by minus the box's pan), and the range of the throws is cut into
    ``bins_per_dim`` equal intervals per dimension. Streams: ``(kind, 0)`` for the panel,
    ``(kind, 1 + e)`` for expert ``e``'s throws.
    """
    n_experts = check_int("n_experts", n_experts, min_value=1)
    throws_per_expert = check_int("throws_per_expert", throws_per_expert, min_value=2)
    panel = make_expert_panel(n_experts, keyed_generator(rng_seed, kind, 0))
    vectors = []
    for e, expert in enumerate(panel):
        g = keyed_generator(rng_seed, kind, 1 + e)
        box = draw_configurations(g.integers(N_STATES, size=throws_per_expert), g)
        throw = expert.throw(box, g)
        q_box = throw.q.copy()
        q_box[:, 0] -= box.pan_rad
        vectors.append(expert.arm.action_vector(q_box, throw.qdot))
    return ActionQuantiser.from_samples(np.concatenate(vectors), bins_per_dim)


class JunctionCells:
    """Seed 000's junction cells as throws: each cell enacted as its centre.

    Parameters
    ----------
    quantiser : ActionQuantiser
        The 18-dimension quantiser (:func:`calibration_quantiser`).
    arm : HumanArm, default ROBOT_ARM
    start_elevation_deg : float, default 45
        The robot's aimed throw at this elevation is the least-squares fit's start.
    """

    def __init__(self, quantiser: ActionQuantiser, *, arm: HumanArm = ROBOT_ARM,
                 start_elevation_deg: float = 45.0) -> None:
        if quantiser.n_dims != 18:
            raise InputError(f"quantiser must have 18 dimensions; got {quantiser.n_dims}.")
        self.quantiser = quantiser
        self.arm = arm
        states = np.arange(N_STATES)
        self._start_q, _ = command_throws(state_distance_m(states),
                                          np.radians(start_elevation_deg), 0.0, 0.0, arm=arm)
        self._cache: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}

    @property
    def n_actions(self) -> int:
        return self.quantiser.n_actions

    @property
    def dims(self) -> tuple[int, ...]:
        return (self.quantiser.bins_per_dim,) * self.quantiser.n_dims

    def commands(self, states, cells) -> tuple[np.ndarray, np.ndarray]:
        """Box-frame joint commands ``(q, qdot)``, each (n, 5), of cells in states."""
        states = np.atleast_1d(np.asarray(states, dtype=np.int64))
        cells = np.atleast_1d(np.asarray(cells, dtype=np.int64))
        missing = [(int(s), int(c)) for s, c in zip(states, cells)
                   if (int(s), int(c)) not in self._cache]
        missing = list(dict.fromkeys(missing))
        if missing:
            ms = np.array([m[0] for m in missing])
            mc = np.array([m[1] for m in missing])
            q, qdot = joints_from_junctions(self.arm, self.quantiser.centres(mc),
                                            self._start_q[ms])
            for key, qi, qdi in zip(missing, q, qdot):
                self._cache[key] = (qi, qdi)
        pairs = [self._cache[(int(s), int(c))] for s, c in zip(states, cells)]
        return np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs])

    def clear_cache(self) -> None:
        """Forget the cells' commands (they are recomputed on demand)."""
        self._cache.clear()


class JunctionTrialWorld:
    """Throws of junction cells flown through physics, each keyed by ``(kind, run, s, a, t)``.

    Each throw draws its box (tilt and pan within the state's bins), its execution noise
    and its decoder-error draw from its own stream, so the outcome of throw ``t`` of cell
    ``a`` in state ``s`` is the same for every learner. Rows, outcomes and runs as in
    :class:`neurocoach.learn.compare.TableWorld`.

    Parameters
    ----------
    cells : JunctionCells
    noise : ExecutionNoise
        The performer's noise during teaching.
    rng_seed, kind : int
    runs : sequence of int
        The runs of the batch (row ``i`` is state ``i % 36`` of run ``runs[i // 36]``).
    """

    def __init__(self, cells: JunctionCells, noise: ExecutionNoise, rng_seed: int,
                 kind: int, runs) -> None:
        self.cells = cells
        self.noise = noise
        self.rng_seed = rng_seed
        self.kind = kind
        self.runs = tuple(int(r) for r in runs)
        self.n_states = N_STATES
        self.n_rows = len(self.runs) * N_STATES
        self.n_actions = cells.n_actions

    def outcomes(self, rows, actions, occurrence) -> tuple[np.ndarray, np.ndarray]:
        """True outcomes and decoder-error draws of the throws, each shape (n,)."""
        run_index, states = np.divmod(np.asarray(rows), N_STATES)
        boxes, zs, errors = [], [], []
        for r, s, a, t in zip(run_index, states, actions, occurrence):
            g = keyed_generator(self.rng_seed, self.kind, self.runs[r], int(s), int(a), int(t))
            boxes.append(draw_configurations(np.array([s]), g))
            zs.append(g.standard_normal(10))
            errors.append(g.random())
        box = RingConfiguration(np.concatenate([b.distance_m for b in boxes]),
                                np.concatenate([b.tilt_rad for b in boxes]),
                                np.concatenate([b.pan_rad for b in boxes]))
        q, qdot = self.cells.commands(states, actions)
        success, _ = fly(q, qdot, box, np.stack(zs), self.noise, arm=self.cells.arm)
        return success, np.array(errors)


class JunctionEvaluator:
    """Success of planned junction cells on fresh robot throws, measured once per cell.

    Parameters
    ----------
    cells : JunctionCells
    n_throws : int
        Fresh throws per (state, cell), from the stream ``(kind, state, cell)``.
    rng_seed, kind : int
    noise : ExecutionNoise, default ROBOT_NOISE
    """

    def __init__(self, cells: JunctionCells, n_throws: int, rng_seed: int, kind: int,
                 noise: ExecutionNoise = ROBOT_NOISE) -> None:
        self.cells = cells
        self.n_throws = check_int("n_throws", n_throws, min_value=1)
        self.rng_seed = rng_seed
        self.kind = kind
        self.noise = noise
        self._measured: dict[tuple[int, int], float] = {}

    def __call__(self, rows, actions) -> np.ndarray:
        states = np.asarray(rows) % N_STATES
        keys = [(int(s), int(a)) for s, a in zip(states, actions)]
        todo = list(dict.fromkeys(k for k in keys if k not in self._measured))
        if todo:
            ts = np.array([k[0] for k in todo])
            ta = np.array([k[1] for k in todo])
            q, qdot = self.cells.commands(ts, ta)
            rates = success_rates(q, qdot, ts, ta, self.n_throws, self.noise, self.rng_seed,
                                  self.kind, arm=self.cells.arm)
            self._measured.update(zip(todo, rates.tolist()))
        return np.array([self._measured[k] for k in keys])
