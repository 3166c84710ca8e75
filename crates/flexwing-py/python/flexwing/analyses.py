"""The analyses: each runs the same library function as the command line, with the GIL
released, and returns a result whose ``to_dict()`` is the command's ``--json`` output (without
its ``output_folder``)."""

import copy
import json

import numpy as np

from . import _native
from .deck import Deck
from .errors import SolveError
from .models import patil_aircraft, patil_wing


def _deck(deck):
    if deck is None:
        return patil_wing()
    if not isinstance(deck, Deck):
        raise TypeError(f"expected a flexwing.Deck, got {type(deck).__name__}")
    return deck


class Result:
    """What an analysis returns: its report (``to_dict()``) and its arrays (attributes)."""

    def __init__(self, report, arrays):
        self._report = report
        for key, value in arrays.items():
            setattr(self, key, value)

    def to_dict(self):
        """The report as the command line's ``--json`` writes it (without ``output_folder``)."""
        return copy.deepcopy(self._report)

    def __repr__(self):
        return f"<{type(self).__name__}>"


class StaticResult(Result):
    """A converged nonlinear steady state.

    Arrays (SI units): ``state`` (the scaled state vector), ``node_positions`` and
    ``deformed_nodes`` (n x 3, frame a), ``displacements`` (n x 3, a), ``rotation_vectors``
    (n x 3, a; angle <= pi times the axis), ``element_forces`` and ``element_moments``
    (elements x 3, deformed section frame B).
    """

    @property
    def points(self):
        """Displacement of every named node: ``{"tip": array([u1, u2, u3])}`` [m]."""
        return {p["point"]: np.array(p["displacement"]) for p in self._report["points"]}

    @property
    def instability(self):
        """What is statically unstable about this equilibrium, or None."""
        return self._report["instability"]


class ModesResult(Result):
    """Modes about the undeformed or deformed state: ``eigenvalues`` (complex, 1/s),
    ``shapes`` (modes x nodes x 6: u1, u2, u3, and rotation parameters, frame a), and
    ``node_positions``. Statically unstable real roots, if any, come first."""

    @property
    def frequencies(self):
        """Damped frequencies Im(s) [rad/s]."""
        return self.eigenvalues.imag.copy()

    @property
    def frequencies_hz(self):
        """Damped frequencies [Hz]."""
        return self.eigenvalues.imag / (2.0 * np.pi)

    @property
    def kinds(self):
        """Dominant kind of each mode (flatwise, edgewise, torsion, axial)."""
        return [m["kind"] for m in self._report["modes"]]


class FlutterResult(Result):
    """A stability sweep over flight speed: ``speeds`` [m/s], ``eigenvalues`` (speeds x tracked
    modes, complex, 1/s), ``tip_displacements`` (speeds x 3, the largest element-centre
    displacement: the paper's tip displacement), and the crossings found."""

    @property
    def crossings(self):
        """Flutter and divergence onsets and offsets, by speed (dicts)."""
        return copy.deepcopy(self._report["crossings"])

    def _first(self, kind):
        onsets = [c for c in self._report["crossings"] if c["kind"] == kind and c["onset"]]
        return min(onsets, key=lambda c: c["speed_m_s"]) if onsets else None

    @property
    def flutter_speed(self):
        """The lowest flutter onset speed [m/s], or None if the sweep found none."""
        c = self._first("flutter")
        return None if c is None else c["speed_m_s"]

    @property
    def flutter_frequency(self):
        """The frequency at the lowest flutter onset [rad/s], or None."""
        c = self._first("flutter")
        return None if c is None else c["frequency_rad_s"]

    @property
    def divergence_speed(self):
        """The lowest divergence onset speed [m/s], or None."""
        c = self._first("divergence")
        return None if c is None else c["speed_m_s"]

    @property
    def failures(self):
        """Speeds that failed, with the reason: ``[(speed, message)]``."""
        return [(f["speed"], f["error"]) for f in self._report["failures"]]

    @property
    def direct(self):
        """The crossings solved directly (``direct=True``), in the order of ``crossings``: dicts
        with ``boundary``, ``point`` (``speed``, ``frequency``, ``state``, ``vector``, ...) and
        ``sensitivities`` (``parameter``, ``value``, ``d_speed``, ``d_frequency``), or
        ``error``. Empty without ``direct``."""
        return copy.deepcopy(self._report.get("direct", []))

    @property
    def warnings(self):
        """What the sweep could not settle."""
        return list(self._report["warnings"])

    @property
    def unresolved(self):
        """Why the answer is unknown (failed speeds where an instability could hide), or None."""
        return self._report["unresolved"]


def static(deck=None, *, plain_element=False):
    """Nonlinear static equilibrium under the deck's loads, gravity and flight condition
    (``flexwing static``). Default deck: the Patil wing."""
    text, arrays = _native.run_static(_deck(deck)._source(), bool(plain_element))
    return StaticResult(json.loads(text), arrays)


def modes(deck=None, *, count=8, aero=False, deformed=False, plain_element=False):
    """Natural frequencies and mode shapes (``flexwing modes``): in vacuo, or with the airloads
    at the deck's flight condition (``aero=True``), about the undeformed state or the deformed
    static equilibrium (``deformed=True``)."""
    text, arrays = _native.run_modes(
        _deck(deck)._source(), int(count), bool(aero), bool(deformed), bool(plain_element)
    )
    return ModesResult(json.loads(text), arrays)


def speed_grid(start, stop, step):
    """The speeds ``start, start + step, ...`` up to ``stop``: the command line's
    ``--speeds START:STOP:STEP``."""
    return np.array(_native.speed_grid(float(start), float(stop), float(step)))


def flutter(
    deck=None,
    *,
    speeds,
    modes=6,
    linear=False,
    alpha=None,
    plain_element=False,
    direct=False,
    sensitivities=(),
):
    """Aeroelastic stability against flight speed (``flexwing flutter``): the V-g data and the
    flutter and divergence speeds, each refined to 0.01 m/s.

    ``speeds``: ``(start, stop, step)`` as the command line's ``--speeds``, or the speeds
    themselves (increasing). ``alpha``: root angle of attack [deg] in place of the deck's.
    ``linear``: linearise about the undeformed state (the paper's linear analysis).
    ``direct``: also solve every crossing directly (``flutter --direct``: Newton on the steady
    state, the eigen-condition and the vector together, to round-off); ``sensitivities``: deck
    paths whose derivatives of the boundary speed and frequency the adjoint gives
    (``--sensitivities``; implies ``direct``). Both land in ``result.direct``.
    """
    if isinstance(speeds, tuple) and len(speeds) == 3:
        grid = list(speed_grid(*speeds))
    else:
        grid = [float(u) for u in np.asarray(speeds, dtype=float).ravel()]
    text, arrays = _native.run_flutter(
        _deck(deck)._source(),
        grid,
        int(modes),
        bool(linear),
        None if alpha is None else float(alpha),
        bool(plain_element),
        bool(direct),
        [str(p) for p in sensitivities],
    )
    return FlutterResult(json.loads(text), arrays)


def _aircraft(deck):
    return patil_aircraft() if deck is None else _deck(deck)


def _speeds(speeds):
    if speeds is None:
        return None
    if isinstance(speeds, tuple) and len(speeds) == 3:
        return list(speed_grid(*speeds))
    return [float(u) for u in np.asarray(speeds, dtype=float).ravel()]


class TrimResult(Result):
    """Trims of the free-flying aircraft: ``speeds`` [m/s], ``root_aoa_deg``, ``elevator_deg``,
    ``thrust_n`` (NaN where the aircraft has no such control) and ``tip_displacements``
    (speeds x 3) of the trims that converged; ``failures`` lists the others."""

    @property
    def failures(self):
        """Speeds that did not trim, with the reason: ``[(speed, message)]``."""
        return [(f["speed_m_s"], f["error"]) for f in self._report["failures"]]


class FlightModesResult(Result):
    """Flight-dynamics roots about each trim: ``speeds`` and ``eigenvalues`` (a list of complex
    arrays, one per speed), classified in ``modes`` (per speed, a list of dicts with ``name``,
    ``eigenvalue``, ``frequency_rad_s``, ``damping_ratio``, ``description``), and their
    eigenvectors in ``vectors`` (per speed, roots x unknowns, complex, in the scaled state
    space of the free-free system, whose unknowns ``unknown_names`` names: rigid-body
    velocities, element and node blocks, inflow)."""

    def _points(self):
        r = self._report
        return [r] if "trim" in r else r["points"]

    @property
    def modes(self):
        """Per speed, the classified roots."""
        return [copy.deepcopy(p["modes"]) for p in self._points()]

    def root(self, name, point=0):
        """The eigenvalue of the named root (``"phugoid"``, ``"short_period"``, ...) at speed
        number ``point``, or None."""
        for m in self._points()[point]["modes"]:
            if m["name"] == name:
                return complex(m["eigenvalue"]["re"], m["eigenvalue"]["im"])
        return None

    def vector(self, name, point=0):
        """The eigenvector of the named root at speed number ``point`` (``unknown_names``
        names its entries), or None."""
        for k, m in enumerate(self._points()[point]["modes"]):
            if m["name"] == name:
                return self.vectors[point][k].copy()
        return None

    @property
    def failures(self):
        """Speeds that failed, with the reason: ``[(speed, message)]``."""
        return [(f["speed_m_s"], f["error"]) for f in self._report["failures"]]


def trim(deck=None, *, speeds=None, plain_element=False):
    """Trim the free-flying aircraft (``flexwing trim``; default deck: the Patil aircraft) at
    the deck's flight speed, or at each of ``speeds`` (``(start, stop, step)`` or a list)."""
    text, arrays = _native.run_trim(_aircraft(deck)._source(), _speeds(speeds), bool(plain_element))
    return TrimResult(json.loads(text), arrays)


def flight_modes(deck=None, *, speed=None, speeds=None, count=40, plain_element=False):
    """Trim, then the flight-dynamics roots of the free aircraft (``flexwing flight-modes``),
    each classified from its eigenvector. ``speed``: one speed in place of the deck's;
    ``speeds``: a root locus over speed; ``count``: roots nearest the origin to compute."""
    grid = _speeds(speeds)
    single = grid is None
    if grid is None and speed is not None:
        grid = [float(speed)]
    text, arrays = _native.run_flight_modes(
        _aircraft(deck)._source(), grid, int(count), single, bool(plain_element)
    )
    return FlightModesResult(json.loads(text), arrays)


class SimulationResult(Result):
    """A time march (``flexwing simulate``), every state a row.

    Arrays: ``history`` (states x 10, the columns ``history_columns``: time [s], the watched
    element's displacement change du1, du2, du3 [m] (frame a) and rotation-parameter change,
    the last element's u3 change [m] and twist change [rad], the first element's bending
    moment M2 change [N m]; changes are from the steady state or trim), ``watched`` (states x
    watched elements x 5: du1, du2, du3 [m], twist change [rad], M2 change [N m], in the order
    of ``watch``), ``frames`` (frames x nodes x 3: deformed node positions every ``frames``
    steps, frame a) with ``frame_times``, ``steady_state`` (the state marched from) and
    ``end_state`` (the march state at its end, for ``simulate(restart=...)``).
    """

    @property
    def time(self):
        """Time of every state [s]."""
        return self.history[:, 0].copy()

    def column(self, name):
        """The history column ``name`` (one of ``history_columns``, e.g. ``"tip_du3_m"``)."""
        return self.history[:, list(self.history_columns).index(name)].copy()

    @property
    def tip_du3(self):
        """The last element's u3 change [m] (the wing tip's plunge)."""
        return self.column("tip_du3_m")

    @property
    def tip_twist(self):
        """The last element's twist change [rad]."""
        return self.column("tip_twist_rad")

    @property
    def root_bending_moment(self):
        """The first element's bending-moment change M2 [N m] (the wing root's)."""
        return self.column("root_dm2_n_m")

    @property
    def failure(self):
        """The step that failed (dict with ``step``, ``time``, ``error``), or None."""
        return copy.deepcopy(self._report["failure"])


def simulate(
    deck=None,
    *,
    alpha=None,
    speed=None,
    dt=0.005,
    steps=400,
    time=None,
    tol=None,
    mode=1,
    flight_mode=None,
    amplitude=0.01,
    scheme="alpha",
    gust=None,
    turbulence=None,
    stall=False,
    watch=(),
    restart=None,
    frames=None,
    plain_element=False,
):
    """Time marching (``flexwing simulate``): from the steady state (a supported wing) or the
    trim (a free-flying aircraft), released along aeroelastic mode ``mode`` (or flight mode
    ``flight_mode``: phugoid, short_period, dutch_roll, roll, spiral) by ``amplitude`` [m], or
    driven from the undisturbed state by a ``gust`` ``(W0, H)`` or ``(W0, H, T0)`` (peak
    velocity [m/s] upward, gradient length [m], start [s], default 0.1) and/or ``turbulence``
    ``(sigma, L)``, ``(sigma, L, seed)`` or ``(sigma, L, seed, "dryden" | "von-karman")``.

    ``dt``: the time step [s] (the first one with ``tol``, the local error tolerance of
    adaptive steps); ``steps`` or ``time`` [s]: the length; ``scheme``: ``"alpha"``,
    ``"alpha=R"``, ``"midpoint"``, ``"bdf2"`` or ``"theta=T"``; ``stall``: ONERA dynamic stall
    with the generic curves; ``watch``: element numbers for ``result.watched``; ``frames``:
    keep the deformed shape every so many steps; ``restart``: a previous result (or its
    ``end_state``) to continue.

    A step that fails raises ``SolveError`` whose ``result`` attribute holds the march up to
    it; an invalid argument raises ``AnalysisRefused`` naming it.
    """
    if isinstance(restart, SimulationResult):
        restart = restart.end_state
    if gust is not None:
        gust = tuple(float(v) for v in gust)
        if len(gust) == 2:
            gust = (*gust, 0.1)
        if len(gust) != 3:
            raise ValueError("gust: expected (W0, H) or (W0, H, T0)")
    if turbulence is not None:
        t = list(turbulence)
        if not 2 <= len(t) <= 4:
            raise ValueError("turbulence: expected (sigma, L[, seed[, spectrum]])")
        sigma, length = float(t[0]), float(t[1])
        seed = int(t[2]) if len(t) > 2 else 1
        spectrum = str(t[3]) if len(t) > 3 else "dryden"
        turbulence = (sigma, length, seed, spectrum)
    text, arrays, failure = _native.run_simulate(
        _deck(deck)._source(),
        None if alpha is None else float(alpha),
        None if speed is None else float(speed),
        float(dt),
        int(steps),
        None if time is None else float(time),
        None if tol is None else float(tol),
        int(mode),
        None if flight_mode is None else str(flight_mode),
        float(amplitude),
        str(scheme),
        gust,
        turbulence,
        bool(stall),
        [int(e) for e in watch],
        restart,
        None if frames is None else int(frames),
        bool(plain_element),
    )
    result = SimulationResult(json.loads(text), arrays)
    if failure is not None:
        error = SolveError(failure)
        error.result = result
        raise error
    return result
