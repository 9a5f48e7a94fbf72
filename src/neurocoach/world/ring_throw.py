"""Physics of the ring-throw game (seed 000): a ball thrown through a tilted ring.

The game
--------
An expert stands at a fixed spot and throws a ball through a circular opening on top of
a box that sits on a pan-tilt platform (seed 000, sections I-II). A game *state* is the
box's radial distance (4, 5, 6 or 7 ft), the opening's tilt (three 10 deg bins in
[0, 30) deg) and its pan (three 15 deg bins in [-15, 30) deg): 4 x 3 x 3 = 36 states,
indexed ``(distance_idx * 3 + tilt_idx) * 3 + pan_idx``.

Frame and interpretation (ours; the paper does not define them)
-----------------------------------------------------------------
* World frame: the thrower's standing point on the floor is the origin, +x is the
  direction the thrower faces at pan 0, +z is up, +y is the thrower's left.
* **Pan** is the azimuth of the box as seen from the thrower, positive toward +y
  (counter-clockwise seen from above). The ring centre lies at horizontal radial
  distance ``d`` from the origin at that azimuth, at the ring height:
  ``c = (d cos(pan), d sin(pan), ring_height_m)``. This is why a robot takes the pan
  angle with its waist joint (seed 000, II.E).
* **Tilt** rotates the opening's outward normal, initially +z, *away from the
  thrower* about the horizontal axis perpendicular to the line of sight:
  ``n = (sin(tilt) cos(pan), sin(tilt) sin(pan), cos(tilt))``. The opening then faces
  away, its far edge lower than its near edge, so a ball arriving from the thrower on
  a descending path at angle ``beta`` below horizontal sees the aperture foreshortened
  by ``sin(beta - tilt) / sin(beta)`` along the line of sight, and cannot enter at all
  when ``beta <= tilt``. A steeper tilt therefore makes the game harder and favours
  higher lobs.

Success and precision
---------------------
* **Success** (the ball enters the box): the ball centre crosses the opening plane
  moving inward (against ``n``) at a point within ``opening_radius_m - ball_radius_m``
  of the ring centre. Only the first inward crossing counts (with gravity the signed
  height above the plane is concave in time, so there is at most one). The box walls
  and the rim are not modelled: a ball that clips the rim counts by its centre alone.
* **Precision** (seed 000, IV.B): the 2-D horizontal distance ``miss_radial_m``
  between the ring centre and the point where the ball centre descends through the
  ring-centre height, ignoring z. The paper reports the fraction of throws within
  6, 8 and 10 inches (:data:`PRECISION_THRESHOLDS_M`).

Physics
-------
Point-mass ball with gravity and quadratic air drag,
``a = g - (rho C_d A / (2 m)) |v| v``, no spin (no Magnus force) and no wind, so a flight
stays in the vertical plane of its release velocity. The whole batch is integrated
at once with classical fourth-order Runge-Kutta at a fixed step; crossings inside a
step are located on the cubic Hermite interpolant of the step's end positions and
velocities (exact for a drag-free parabola) by Newton iterations.

Parameter values (:class:`RingThrowGeometry` defaults)
-------------------------------------------------------
* Ball: a tennis ball, ITF Rules of Tennis, Appendix I (type 2 ball): diameter
  6.54-6.86 cm and mass 56.0-59.4 g; we take the mid values, radius 0.0335 m and mass
  0.0577 kg.
* Drag coefficient 0.55: a non-spinning new tennis ball at throwing Reynolds numbers
  (Mehta & Pallis 2001, "Sports ball aerodynamics: effects of velocity, spin and
  surface roughness"; Goodwill, Chin & Haake 2004, "Aerodynamics of spinning and
  non-spinning tennis balls", J. Wind Eng. Ind. Aerodyn. 92, report C_d of about
  0.5-0.6 for non-spinning balls).
* Air density 1.204 kg/m^3: dry air at 20 deg C and 101.325 kPa (indoor laboratory).
* Gravity 9.80665 m/s^2: standard gravity (CGPM 1901).
* Opening radius 0.10 m (a 20 cm hole, three ball diameters): the paper calls it a
  "narrow hole" and gives no size; 0.10 m leaves a 6.65 cm margin for the ball centre,
  which makes the 4-7 ft game hard but doable, in line with the paper's 58 +- 6 %
  expert error rate (see :mod:`neurocoach.people.throwers`).
* Ring height 0.60 m: the top of a box on a platform, not given in the paper; chosen
  below the release height of an underarm toss so that every throw is a descending
  lob.
* Integration step 20 ms (RK4 with the crossing located on each step's cubic Hermite:
  position error below 3 nm and flight-time error below 1 ns over 50 random lobs against
  :func:`scipy.integrate.solve_ivp`'s DOP853 at 1e-12, where 5 ms gave 0.01 nm at 2.9
  times the cost; the tests check 0.1 um) and a 3 s flight cap.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from neurocoach._validate import InputError, check_float

logger = logging.getLogger(__name__)

__all__ = [
    "DISTANCES_FT",
    "TILT_BINS_DEG",
    "PAN_BINS_DEG",
    "N_STATES",
    "FOOT_M",
    "INCH_M",
    "PRECISION_THRESHOLDS_M",
    "RingThrowGeometry",
    "DEFAULT_GEOMETRY",
    "RingConfiguration",
    "ThrowOutcome",
    "state_index",
    "state_description",
    "state_index_of",
    "draw_configurations",
    "ring_centre_m",
    "opening_normal",
    "simulate_throws",
]

#: Radial distances of the box from the thrower, in feet (seed 000, IV.B).
DISTANCES_FT: tuple[int, ...] = (4, 5, 6, 7)
#: Tilt bins of the opening, half-open [lo, hi) in degrees (seed 000, IV.B).
TILT_BINS_DEG: tuple[tuple[float, float], ...] = ((0.0, 10.0), (10.0, 20.0), (20.0, 30.0))
#: Pan bins of the box azimuth, half-open [lo, hi) in degrees (seed 000, IV.B).
PAN_BINS_DEG: tuple[tuple[float, float], ...] = ((-15.0, 0.0), (0.0, 15.0), (15.0, 30.0))
#: Number of game states, 4 distances x 3 tilts x 3 pans.
N_STATES: int = len(DISTANCES_FT) * len(TILT_BINS_DEG) * len(PAN_BINS_DEG)

#: One international foot in metres (exact, 1959 international yard and pound agreement).
FOOT_M: float = 0.3048
#: One inch in metres (exact).
INCH_M: float = 0.0254
#: The paper's precision radii, 6, 8 and 10 inches, in metres (seed 000, Fig. 7).
PRECISION_THRESHOLDS_M: tuple[float, ...] = (6 * INCH_M, 8 * INCH_M, 10 * INCH_M)

_N_TILT = len(TILT_BINS_DEG)
_N_PAN = len(PAN_BINS_DEG)


@dataclass(frozen=True)
class RingThrowGeometry:
    """Sizes and physical constants of the ring-throw world.

    Parameters
    ----------
    opening_radius_m : float, default 0.10
        Radius of the circular opening (m). Not given by the paper; see module notes.
    ring_height_m : float, default 0.60
        Height of the ring centre (the box top) above the floor (m). Not given by the
        paper; see module notes.
    ball_radius_m : float, default 0.0335
        Ball radius (m), ITF tennis ball mid-range.
    ball_mass_kg : float, default 0.0577
        Ball mass (kg), ITF tennis ball mid-range.
    drag_coefficient : float, default 0.55
        Quadratic drag coefficient (dimensionless); 0 gives a drag-free parabola.
        Mehta & Pallis (2001), Goodwill et al. (2004).
    air_density_kgpm3 : float, default 1.204
        Air density (kg/m^3), dry air at 20 deg C, sea level.
    gravity_mps2 : float, default 9.80665
        Gravitational acceleration (m/s^2), standard gravity.
    dt_s : float, default 0.02
        Fixed integration step (s).
    max_flight_time_s : float, default 3.0
        Flights are cut off after this time (s).
    """

    opening_radius_m: float = 0.10
    ring_height_m: float = 0.60
    ball_radius_m: float = 0.0335
    ball_mass_kg: float = 0.0577
    drag_coefficient: float = 0.55
    air_density_kgpm3: float = 1.204
    gravity_mps2: float = 9.80665
    dt_s: float = 0.02
    max_flight_time_s: float = 3.0

    def __post_init__(self) -> None:
        check_float("ball_radius_m", self.ball_radius_m, min_value=0.0, min_inclusive=False)
        check_float(
            "opening_radius_m",
            self.opening_radius_m,
            min_value=self.ball_radius_m,
            min_inclusive=False,
        )
        check_float("ring_height_m", self.ring_height_m, min_value=0.0)
        check_float("ball_mass_kg", self.ball_mass_kg, min_value=0.0, min_inclusive=False)
        check_float("drag_coefficient", self.drag_coefficient, min_value=0.0)
        check_float("air_density_kgpm3", self.air_density_kgpm3, min_value=0.0)
        check_float("gravity_mps2", self.gravity_mps2, min_value=0.0, min_inclusive=False)
        check_float("dt_s", self.dt_s, min_value=0.0, max_value=0.05, min_inclusive=False)
        check_float(
            "max_flight_time_s", self.max_flight_time_s, min_value=self.dt_s
        )

    @property
    def drag_per_m(self) -> float:
        """Drag constant ``k = rho C_d pi r^2 / (2 m)`` (1/m); drag acceleration is ``k |v| v``."""
        area_m2 = np.pi * self.ball_radius_m**2
        return 0.5 * self.air_density_kgpm3 * self.drag_coefficient * area_m2 / self.ball_mass_kg

    @property
    def entry_radius_m(self) -> float:
        """Largest distance (m) of the ball centre from the ring centre that still enters."""
        return self.opening_radius_m - self.ball_radius_m


#: The default world.
DEFAULT_GEOMETRY = RingThrowGeometry()


@dataclass(frozen=True)
class RingConfiguration:
    """Continuous box configurations, one per throw.

    Parameters
    ----------
    distance_m : ndarray of shape (n,)
        Horizontal radial distance of the ring centre from the thrower's standing point (m).
    tilt_rad : ndarray of shape (n,)
        Tilt of the opening's normal away from the thrower (rad).
    pan_rad : ndarray of shape (n,)
        Azimuth of the box seen from the thrower, positive toward +y (rad).
    """

    distance_m: np.ndarray
    tilt_rad: np.ndarray
    pan_rad: np.ndarray

    def __post_init__(self) -> None:
        arrays = [np.atleast_1d(np.asarray(getattr(self, f), dtype=float))
                  for f in ("distance_m", "tilt_rad", "pan_rad")]
        shapes = {a.shape for a in arrays}
        if len(shapes) != 1 or arrays[0].ndim != 1:
            raise InputError(
                "distance_m, tilt_rad and pan_rad must be 1-D arrays of one length; "
                f"got shapes {[a.shape for a in arrays]}."
            )
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise InputError("RingConfiguration values must be finite.")
        if np.any(arrays[0] <= 0):
            raise InputError("distance_m must be positive.")
        for name, arr in zip(("distance_m", "tilt_rad", "pan_rad"), arrays):
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return int(self.distance_m.shape[0])

    def subset(self, index: np.ndarray) -> RingConfiguration:
        """Return the configurations selected by ``index`` (int or bool array)."""
        return RingConfiguration(
            self.distance_m[index], self.tilt_rad[index], self.pan_rad[index]
        )


@dataclass(frozen=True)
class ThrowOutcome:
    """What happened to a batch of throws.

    Parameters
    ----------
    success : ndarray of bool, shape (n,)
        The ball centre passed inward through the opening plane within
        ``entry_radius_m`` of the ring centre.
    miss_radial_m : ndarray of shape (n,)
        Horizontal distance (m) between the ring centre and the point where the ball
        centre first descends through the ring-centre height; ``inf`` when the ball
        never descends through that height within ``max_flight_time_s`` (for example
        a ball released below the ring and thrown too low).
    crossing_point_m : ndarray of shape (n, 3)
        That descending crossing point (m); ``nan`` rows when there is none.
    flight_time_s : ndarray of shape (n,)
        Time from release to that crossing (s); ``nan`` when there is none.
    entry_offset_m : ndarray of shape (n,)
        Distance (m), in the opening plane, between the ring centre and the first
        inward crossing of the opening plane; ``inf`` when there is none.
    """

    success: np.ndarray
    miss_radial_m: np.ndarray
    crossing_point_m: np.ndarray
    flight_time_s: np.ndarray
    entry_offset_m: np.ndarray

    def within(self, radius_m: float) -> np.ndarray:
        """Return ``miss_radial_m <= radius_m``, shape (n,) bool (the paper's precision)."""
        return self.miss_radial_m <= radius_m


# --------------------------------------------------------------------------- states


def state_index(distance_idx, tilt_idx, pan_idx) -> np.ndarray:
    """Return the state index ``(distance_idx * 3 + tilt_idx) * 3 + pan_idx``.

    Parameters
    ----------
    distance_idx, tilt_idx, pan_idx : int or int array, broadcastable
        Bin indices into :data:`DISTANCES_FT`, :data:`TILT_BINS_DEG`, :data:`PAN_BINS_DEG`.

    Returns
    -------
    ndarray of int
        State indices in ``[0, N_STATES)``.
    """
    return (np.asarray(distance_idx) * _N_TILT + np.asarray(tilt_idx)) * _N_PAN + np.asarray(
        pan_idx
    )


def _split_state(index: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pan_idx = index % _N_PAN
    tilt_idx = (index // _N_PAN) % _N_TILT
    distance_idx = index // (_N_PAN * _N_TILT)
    return distance_idx, tilt_idx, pan_idx


def _as_state_indices(value: object) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value))
    if arr.ndim != 1 or not np.issubdtype(arr.dtype, np.integer):
        raise InputError(
            f"state_index must be an int or a 1-D int array; got {value!r}."
        )
    bad = (arr < 0) | (arr >= N_STATES)
    if np.any(bad):
        raise InputError(
            f"state_index must lie in [0, {N_STATES - 1}]; got {arr[bad][0]}."
        )
    return arr.astype(np.int64)


def state_description(index: int) -> dict:
    """Describe one state.

    Parameters
    ----------
    index : int
        State index in ``[0, 36)``.

    Returns
    -------
    dict
        ``{"distance_ft": int, "tilt_deg": (lo, hi), "pan_deg": (lo, hi)}``.
    """
    (i,) = _as_state_indices(index)
    d, t, p = (int(x) for x in _split_state(np.int64(i)))
    return {
        "distance_ft": DISTANCES_FT[d],
        "tilt_deg": TILT_BINS_DEG[t],
        "pan_deg": PAN_BINS_DEG[p],
    }


def _bin_index(value_deg: np.ndarray, bins: tuple[tuple[float, float], ...]) -> np.ndarray:
    edges = np.array([lo for lo, _ in bins] + [bins[-1][1]])
    idx = np.searchsorted(edges, value_deg, side="right") - 1
    return np.clip(idx, 0, len(bins) - 1)


def state_index_of(distance_m, tilt_rad, pan_rad) -> np.ndarray:
    """Quantise continuous configurations into state indices.

    Distances go to the nearest of :data:`DISTANCES_FT`; tilt and pan to their
    half-open bins, values outside the covered range going to the nearest end bin.

    Parameters
    ----------
    distance_m, tilt_rad, pan_rad : array-like of shape (n,)
        Configuration in metres and radians.

    Returns
    -------
    ndarray of int, shape (n,)
    """
    distance_ft = np.atleast_1d(np.asarray(distance_m, dtype=float)) / FOOT_M
    d_idx = np.argmin(np.abs(distance_ft[:, None] - np.asarray(DISTANCES_FT)[None, :]), axis=1)
    t_idx = _bin_index(np.degrees(np.atleast_1d(tilt_rad)), TILT_BINS_DEG)
    p_idx = _bin_index(np.degrees(np.atleast_1d(pan_rad)), PAN_BINS_DEG)
    return state_index(d_idx, t_idx, p_idx).astype(np.int64)


def draw_configurations(state_index, rng: np.random.Generator) -> RingConfiguration:
    """Draw one continuous box configuration within each given state.

    Parameters
    ----------
    state_index : int or int array of shape (n,)
        State indices in ``[0, 36)``.
    rng : numpy.random.Generator
        Source of randomness.

    Returns
    -------
    RingConfiguration
        ``distance_m`` is exactly the state's foot value in metres; ``tilt_rad`` and
        ``pan_rad`` are uniform within the state's half-open bins.
    """
    index = _as_state_indices(state_index)
    d_idx, t_idx, p_idx = _split_state(index)
    tilt_bins = np.radians(np.asarray(TILT_BINS_DEG))[t_idx]
    pan_bins = np.radians(np.asarray(PAN_BINS_DEG))[p_idx]
    u = rng.random((index.shape[0], 2))
    return RingConfiguration(
        distance_m=np.asarray(DISTANCES_FT, dtype=float)[d_idx] * FOOT_M,
        tilt_rad=tilt_bins[:, 0] + u[:, 0] * (tilt_bins[:, 1] - tilt_bins[:, 0]),
        pan_rad=pan_bins[:, 0] + u[:, 1] * (pan_bins[:, 1] - pan_bins[:, 0]),
    )


# --------------------------------------------------------------------------- geometry


def ring_centre_m(
    config: RingConfiguration, geometry: RingThrowGeometry = DEFAULT_GEOMETRY
) -> np.ndarray:
    """Return the ring centres ``(d cos pan, d sin pan, ring_height_m)``, shape (n, 3), m."""
    d = config.distance_m
    return np.stack(
        [d * np.cos(config.pan_rad), d * np.sin(config.pan_rad),
         np.full_like(d, geometry.ring_height_m)],
        axis=1,
    )


def opening_normal(config: RingConfiguration) -> np.ndarray:
    """Return the opening's outward unit normals, shape (n, 3).

    ``n = (sin tilt cos pan, sin tilt sin pan, cos tilt)``: +z tilted away from the thrower.
    """
    st = np.sin(config.tilt_rad)
    return np.stack(
        [st * np.cos(config.pan_rad), st * np.sin(config.pan_rad), np.cos(config.tilt_rad)],
        axis=1,
    )


# --------------------------------------------------------------------------- flight


def _acceleration(v: np.ndarray, gravity: np.ndarray, drag_per_m: float) -> np.ndarray:
    if drag_per_m == 0.0:
        return np.broadcast_to(gravity, v.shape)
    speed = np.sqrt(np.einsum("ij,ij->i", v, v))[:, None]
    return gravity - drag_per_m * speed * v


def _rk4_step(p, v, dt, gravity, drag_per_m):
    a1 = _acceleration(v, gravity, drag_per_m)
    v2 = v + 0.5 * dt * a1
    a2 = _acceleration(v2, gravity, drag_per_m)
    v3 = v + 0.5 * dt * a2
    a3 = _acceleration(v3, gravity, drag_per_m)
    v4 = v + dt * a3
    a4 = _acceleration(v4, gravity, drag_per_m)
    p_new = p + dt / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
    v_new = v + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return p_new, v_new


def _hermite(p0, v0, p1, v1, dt, tau):
    """Cubic Hermite position (n, 3) and velocity (n, 3) at step fractions ``tau`` (n,)."""
    t = tau[:, None]
    t2, t3 = t * t, t * t * t
    pos = ((2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * dt * v0
           + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * dt * v1)
    vel = ((6 * t2 - 6 * t) * p0 / dt + (3 * t2 - 4 * t + 1) * v0
           + (-6 * t2 + 6 * t) * p1 / dt + (3 * t2 - 2 * t) * v1)
    return pos, vel


def _locate_crossing(p0, v0, p1, v1, dt, w, b, f0, f1):
    """Find tau in [0, 1] where ``w . p(tau) = b`` on the step's Hermite cubic.

    ``w`` (n, 3) and ``b`` (n,) define the surface, ``f0``, ``f1`` (n,) its residuals at
    the step ends (of opposite sign). Newton from the linear-interpolation guess, kept
    inside the step; six iterations reach round-off for a 20 ms step.
    """
    tau = np.clip(f0 / (f0 - f1), 0.0, 1.0)
    for _ in range(6):
        pos, vel = _hermite(p0, v0, p1, v1, dt, tau)
        resid = np.einsum("ij,ij->i", pos, w) - b
        slope = np.einsum("ij,ij->i", vel, w) * dt
        step = np.divide(resid, slope, out=np.zeros_like(resid), where=slope != 0)
        tau = np.clip(tau - step, 0.0, 1.0)
    return tau


def _as_vectors(name: str, value: object) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1 and arr.shape == (3,):
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"{name} must have shape (n, 3); got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be finite.")
    return arr


def simulate_throws(
    release_position_m,
    release_velocity_mps,
    config: RingConfiguration,
    geometry: RingThrowGeometry = DEFAULT_GEOMETRY,
) -> ThrowOutcome:
    """Fly a batch of balls and score each against its own box configuration.

    Parameters
    ----------
    release_position_m : array-like of shape (n, 3)
        Ball-centre position at release, world frame (m).
    release_velocity_mps : array-like of shape (n, 3)
        Ball velocity at release, world frame (m/s).
    config : RingConfiguration
        One box configuration per throw (length n).
    geometry : RingThrowGeometry, default DEFAULT_GEOMETRY
        World sizes and physical constants.

    Returns
    -------
    ThrowOutcome
        Success, precision, crossing point and flight time of each throw.

    Notes
    -----
    All balls are integrated together with RK4 at ``geometry.dt_s``; a ball stops
    once it is descending below ``ring_height_m - opening_radius_m`` (it can no longer
    enter, and its descending crossing of the ring height is behind it) or after
    ``max_flight_time_s``.
    """
    p = _as_vectors("release_position_m", release_position_m)
    v = _as_vectors("release_velocity_mps", release_velocity_mps)
    n = p.shape[0]
    if v.shape[0] != n or len(config) != n:
        raise InputError(
            "release_position_m, release_velocity_mps and config must have one length; "
            f"got {n}, {v.shape[0]} and {len(config)}."
        )
    g = geometry
    h = g.ring_height_m
    gravity = np.array([0.0, 0.0, -g.gravity_mps2])
    k = g.drag_per_m
    dt = g.dt_s
    z_axis = np.array([0.0, 0.0, 1.0])

    centre_all = ring_centre_m(config, g)
    normal_all = opening_normal(config)
    plane_b_all = np.einsum("ij,ij->i", centre_all, normal_all)

    crossing = np.full((n, 3), np.nan)
    flight_time = np.full(n, np.nan)
    entry_offset = np.full(n, np.inf)
    entered = np.zeros(n, dtype=bool)
    z_found = np.zeros(n, dtype=bool)
    plane_found = np.zeros(n, dtype=bool)

    ids = np.arange(n)
    p = p.copy()
    v = v.copy()
    normal, plane_b = normal_all, plane_b_all
    fz = p[:, 2] - h
    fs = np.einsum("ij,ij->i", p, normal) - plane_b
    stop_z = h - g.opening_radius_m
    n_steps = int(np.ceil(g.max_flight_time_s / dt))

    for step in range(n_steps):
        if ids.size == 0:
            break
        p1, v1 = _rk4_step(p, v, dt, gravity, k)
        fz1 = p1[:, 2] - h
        fs1 = np.einsum("ij,ij->i", p1, normal) - plane_b

        hit_z = (fz > 0) & (fz1 <= 0) & ~z_found[ids]
        if np.any(hit_z):
            m = hit_z
            w = np.broadcast_to(z_axis, (int(m.sum()), 3))
            tau = _locate_crossing(p[m], v[m], p1[m], v1[m], dt, w,
                                   np.full(int(m.sum()), h), fz[m], fz1[m])
            pos, _ = _hermite(p[m], v[m], p1[m], v1[m], dt, tau)
            sel = ids[m]
            crossing[sel] = pos
            crossing[sel, 2] = h
            flight_time[sel] = (step + tau) * dt
            z_found[sel] = True

        hit_s = (fs > 0) & (fs1 <= 0) & ~plane_found[ids]
        if np.any(hit_s):
            m = hit_s
            tau = _locate_crossing(p[m], v[m], p1[m], v1[m], dt, normal[m],
                                   plane_b[m], fs[m], fs1[m])
            pos, vel = _hermite(p[m], v[m], p1[m], v1[m], dt, tau)
            sel = ids[m]
            offset = np.linalg.norm(pos - centre_all[sel], axis=1)
            inward = np.einsum("ij,ij->i", vel, normal[m]) < 0
            entry_offset[sel] = offset
            entered[sel] = inward & (offset <= g.entry_radius_m)
            plane_found[sel] = True

        p, v, fz, fs = p1, v1, fz1, fs1
        done = (v[:, 2] < 0) & (p[:, 2] < stop_z)
        if np.any(done):
            keep = ~done
            ids, p, v, fz, fs = ids[keep], p[keep], v[keep], fz[keep], fs[keep]
            normal, plane_b = normal[keep], plane_b[keep]
    if ids.size:
        logger.debug("%d flights reached max_flight_time_s=%g s", ids.size, g.max_flight_time_s)

    miss = np.full(n, np.inf)
    miss[z_found] = np.hypot(
        crossing[z_found, 0] - centre_all[z_found, 0],
        crossing[z_found, 1] - centre_all[z_found, 1],
    )
    return ThrowOutcome(
        success=entered,
        miss_radial_m=miss,
        crossing_point_m=crossing,
        flight_time_s=flight_time,
        entry_offset_m=entry_offset,
    )
