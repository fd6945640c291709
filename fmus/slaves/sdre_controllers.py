"""SDRE tracking controller FMUs (Theorem 3) and the LQR baseline, for both plants.

Model: :mod:`fmus.models.sdre` with the factorizations of :mod:`fmus.models.sdc`. The
controller's output follows its inputs directly (u = -R^-1 B(x)^T (P x - z)); fmi2DoStep
accumulates the cost and, in the online mode, integrates P and z over the step.

Failures. When the law cannot give an input (an uncontrollable pair (A(x), B(x)), a diverged
Riccati state, a non-finite u), ``on_failure`` chooses between fmi2Error and a safe mode
that holds the last input or outputs zero, with one warning. Non-finite diagnostics are not
covered by the safe modes: like every output of our FMUs (:mod:`fmus.slaves.base`), a
non-finite e, controllability, J, sigma or Phi makes the call that would return it fail
with fmi2Error, whatever ``on_failure`` is. A safe mode replaces the input of a law that
failed by a defined one; a non-finite diagnostic has no such replacement: e = r - q2
overflows only when the measured state or the reference is itself beyond any physical range
(the plant or the reference source has failed, not the law), and J or Phi only when the
cost or the integral has overflowed. Holding the last finite value instead would report a
tracking error or a cost the loop does not have, with fmi2OK.
"""
from __future__ import annotations

import numpy as np
from pythonfmu.default_experiment import DefaultExperiment

from ..models import motor_gearbox as mg
from ..models import pendubot as pb
from ..models import rotary_pendulum as rp
from ..models import sdc
from ..models import designs
from ..models import sliding_mode as sm
from ..models.integration import TooManySubsteps
from ..models.sdre import MAX_SUBSTEPS, MODES, ControllerFailure, Design, IntegralAction, Tracker
from ..models.validation import NON_NEGATIVE, POSITIVE, SUBSTEP

from . import motor_gearbox as motor_slave
from . import pendubot as pendubot_slave
from . import rotary_pendulum as rip_slave
from .base import SlaveError, UamsSlave, computed

ON_FAILURE = {0: "fmi2Error", 1: "hold the last input", 2: "output zero"}
_MOTOR_MODEL = ("eta_g", "eta_m", "Kg", "kt", "km", "Rm")  # the motor parameters the controller uses


def _dependencies(state_inputs: tuple[str, ...], control: str, tracked: str) -> dict:
    """Direct feedthrough of a tracking controller's outputs (ModelStructure)."""
    return {control: (*state_inputs, "r", "dr"), "e": (tracked, "r"), "controllability": state_inputs}


class SdreController(UamsSlave):
    """Common FMI part: inputs, weights, mode, diagnostics, failure handling.

    Subclasses define the plant's input names (``state_inputs``), the reference mapping
    (:meth:`reference`, :meth:`reference_rate`), the coordinate change (:meth:`state`), the
    error output ``e`` and the factorization (:meth:`factorization`).
    """

    state_inputs: tuple[str, str, str, str]
    modes: tuple[str, ...] = MODES
    control_name: str
    control_unit: str
    default_q: tuple[float, float, float, float]
    default_r: float
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tracker: Tracker | None = None
        self._provisional_tracker = None
        self._cache: dict | None = None
        self._last_u = 0.0
        self._warned = False
        self._diverged: ControllerFailure | None = None
        invalidate = lambda value: setattr(self, "_cache", None)  # noqa: E731
        for name, unit in zip(self.state_inputs, ("rad", "rad", "rad/s", "rad/s")):
            self.real_input(name, unit, f"measured {name} of the plant", on_set=invalidate)
        self.real_input("r", "rad", "reference of the tracked output", on_set=invalidate)
        self.real_input("dr", "rad/s", "time derivative of the reference", on_set=invalidate)
        self.real_output(self.control_name, self.control_unit, "control input to the plant")
        self.real_output("e", "rad", "tracking error: reference - tracked output")
        self.real_output("controllability", None,
                         "smallest singular value of the column-normalised controllability matrix of (A(x), B(x))")
        self.real_output("J", None, "accumulated cost 1/2 int (e^T Q e + R u^2) dt, eq. 3.4")
        n = len(self.default_q)
        for i, q in enumerate(self.default_q, 1):
            self.real_parameter(f"Q{i}", q, None, f"weight of state error {i} (Q = diag(Q1..Q{n}))", NON_NEGATIVE)
        self.real_parameter("R", self.default_r, None, "weight of the control input", POSITIVE)
        self.integer_parameter("mode", 0, dict(enumerate(self.modes)), "how P and z are obtained")
        self.integer_parameter("on_failure", 0, ON_FAILURE,
                               "what to do when (A(x), B(x)) is uncontrollable or the Riccati state diverges")
        self.real_parameter("min_controllability", 1e-9, None,
                            "controllability measure below which the pair counts as uncontrollable", NON_NEGATIVE)
        self.real_parameter("u_max", 0.0, self.control_unit, "saturation of the output (0: none)", NON_NEGATIVE)
        self.real_parameter("max_substep", 1e-3, "s", "longest RK4 sub-step for P and z (online mode; one "
                            f"step may take at most {MAX_SUBSTEPS} of them)", SUBSTEP)
        self.real_parameter("online_speed", 1.0, None, "online mode: P and z follow their flow this many times "
                            "faster than real time (1: the thesis's form)", POSITIVE)
        self.real_parameter("P_max", 1e9, None, "bound on |P| entries: beyond it the Riccati state has diverged", POSITIVE)
        self.real_parameter("preview_omega", 0.2, "rad/s",
                            "frequency of the reference the preview mode assumes (0: constant)", NON_NEGATIVE)
        self.boolean_parameter("P0_given", False, "online mode: P(0) from P0_ij (true) or the algebraic "
                                                  "Riccati solution at the operating point (false)")
        order = self.riccati_order()
        for i in range(1, order + 1):
            for j in range(i, order + 1):
                self.real_parameter(f"P0_{i}{j}", 0.0, None, f"entry ({i}, {j}) = ({j}, {i}) of P(0) "
                                    "when P0_given (symmetric, positive semi-definite)")

    # -- plant-specific parts -----------------------------------------------------------
    def factorization(self):
        raise NotImplementedError

    def reference(self) -> np.ndarray:
        raise NotImplementedError

    def state(self) -> np.ndarray:
        raise NotImplementedError

    # -- FMI behaviour ------------------------------------------------------------------
    @classmethod
    def riccati_order(cls) -> int:
        """Dimension of P (the state the Riccati equation is on)."""
        return len(cls.default_q)

    def initial_riccati(self) -> np.ndarray | None:
        """P(0) from the P0_ij parameters, or None (the default) unless P0_given (online mode
        only: elsewhere P is not a state, and P0_given is ignored with a warning)."""
        if not self.P0_given or MODES[self.mode] != "online":
            return None
        n = self.riccati_order()
        p = np.empty((n, n))
        for i in range(n):
            for j in range(i, n):
                p[i, j] = p[j, i] = getattr(self, f"P0_{i + 1}{j + 1}")
        smallest = float(np.linalg.eigvalsh(p)[0])
        if smallest < -1e-12 * max(1.0, float(np.max(np.abs(p)))):
            raise SlaveError(f"parameters P0_11..P0_{n}{n} refused: P(0) must be positive semi-definite, "
                             f"its smallest eigenvalue is {smallest:.6g}")
        return p

    def design(self) -> Design:
        n = len(self.default_q)
        return Design(tuple(getattr(self, f"Q{i}") for i in range(1, n + 1)), self.R, np.eye(n))

    def reference_rate(self) -> np.ndarray:
        """The reference vector's derivative for a reference from the exosystem (eq. 4.11-4.12)
        of frequency preview_omega (r'' = -omega^2 r); used by the preview mode."""
        raise NotImplementedError

    def initialize(self) -> None:
        if self.P0_given and MODES[self.mode] != "online":
            self.warn(f"P0_given ignored: P(0) is used by the online mode only, mode = {self.mode} "
                      f"({MODES[self.mode]})")
        try:
            self.tracker = self.make_tracker()
        except ControllerFailure as err:
            raise SlaveError(f"cannot design the controller at the operating point: {err}") from None
        self._cache = None

    def make_tracker(self):
        """The controller's state machine: evaluate(x, ref, ref_rate) and advance(x, ref, h, ev)."""
        return Tracker(self.factorization(), self.design(), **self.tracker_options())

    def tracker_options(self) -> dict:
        """The parameters every SDRE-based law shares (keyword arguments of Tracker)."""
        return dict(mode=MODES[self.mode], max_substep=self.max_substep,
                    min_controllability=self.min_controllability, p_max=self.P_max,
                    preview_omega=self.preview_omega, p_initial=self.initial_riccati(),
                    online_speed=self.online_speed)

    def _evaluate(self) -> dict:
        if self._cache is None:
            tracker = self.tracker
            if tracker is None:  # initialisation mode: the outputs at t = 0 (see _provisional)
                tracker = self._provisional()
                if tracker is None:
                    return {"u": 0.0, "controllability": 0.0, "stage_cost": 0.0}
            x, ref = self.state(), self.reference()
            try:
                if self._diverged is not None:
                    raise self._diverged
                rate = self.reference_rate() if self.modes[self.mode] == "preview" else None
                ev = tracker.evaluate(x, ref, rate)
                ev["_x"], ev["_ref"] = x, ref
            except ControllerFailure as err:
                if self.tracker is None:
                    return {"u": 0.0, "controllability": 0.0, "stage_cost": 0.0}
                ev = self._safe_mode(err)
            u = ev["u"]
            if self.u_max > 0.0:
                u = min(max(u, -self.u_max), self.u_max)
            ev["u"] = u
            if self.tracker is None:
                return ev  # parameters may still change: nothing is kept
            self._last_u = u
            self._cache = ev
        return self._cache

    def _provisional(self):
        """In initialisation mode, the controller the current parameters make (so that the
        initial outputs are those at t = 0, as importers that propagate initial values through
        several FMUs need), or None while they do not make one: fmi2ExitInitializationMode
        then reports why. Built once per set of parameters."""
        if self._provisional_tracker is None:
            try:
                self._provisional_tracker = self.make_tracker()
            except (SlaveError, ControllerFailure, ValueError):
                return None
        return self._provisional_tracker

    def parameters_changed(self) -> None:
        self._provisional_tracker = None

    def _safe_mode(self, err: ControllerFailure) -> dict:
        if self.on_failure == 0:
            raise SlaveError(str(err))
        if not self._warned:
            self._warned = True
            self.warn(f"{err}; safe mode: {ON_FAILURE[self.on_failure]}")
        u = self._last_u if self.on_failure == 1 else 0.0
        return {"u": u, "controllability": 0.0, "stage_cost": 0.0, "failed": True}

    def step(self, t: float, h: float) -> None:
        ev = self._evaluate()
        if self.tracker is not None and not ev.get("failed"):
            try:
                self.tracker.advance(ev["_x"], ev["_ref"], h, ev)
            except TooManySubsteps as err:  # the step and max_substep, not the law: no safe mode
                raise SlaveError(str(err)) from None
            except ControllerFailure as err:
                self._safe_mode(err)
                self._diverged = err  # the safe mode holds from now on
        self._cache = None

    def output_u(self) -> float:
        return self._evaluate()["u"]

    controllability = computed(lambda self: self._evaluate()["controllability"])
    J = computed(lambda self: self.tracker.cost if self.tracker else 0.0)


class SdrePendubot(SdreController):
    """SDRE tracking controller for the Pendubot (Theorem 3, section 4.1.2): link 2 angle q2
    tracks r while q1 + q2 = pi/2 (link 2 upright), reference vector (-r, r, -dr, dr) of eq.
    4.2 in x = (q1 - pi/2, q2, q1', q2'). mode = lqr is the LQR baseline about upright. The
    model defaults are the appendix F theta values."""

    description = __doc__
    state_inputs = ("q1", "q2", "dq1", "dq2")
    control_name, control_unit = "tau", "N.m"
    default_q, default_r = designs.PENDUBOT.q, designs.PENDUBOT.r
    output_dependencies = _dependencies(state_inputs, "tau", "q2")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, value in pb.APPENDIX_F_THETA.items():
            unit = (pendubot_slave.THETA | pendubot_slave.COMMON)[name][0]
            self.real_parameter(name, value, unit, f"controller's plant model: {name}", pb.THETA_RULES[name])

    tau = computed(SdreController.output_u)
    e = computed(lambda self: self.r - self.q2)

    def plant_model(self) -> pb.PendubotParameters:
        """The controller's Pendubot model from its theta parameters."""
        try:
            return pb.PendubotParameters(**{n: getattr(self, n) for n in pb.APPENDIX_F_THETA})
        except ValueError as err:
            raise SlaveError(str(err)) from None

    def factorization(self):
        params = self.plant_model()
        return lambda x: sdc.pendubot(params, x)

    def state(self) -> np.ndarray:
        return np.array(sdc.pendubot_to_sdc_state((self.q1, self.q2, self.dq1, self.dq2)))

    def reference(self) -> np.ndarray:
        return sdc.pendubot_reference(self.r, self.dr)

    def reference_rate(self) -> np.ndarray:
        return sdc.pendubot_reference_rate(self.r, self.dr, self.preview_omega)


class SdreRotaryPendulum(SdreController):
    """SDRE tracking controller for the rotary pendulum on the SRV02, output: the motor
    voltage (section 4.2): the arm angle theta tracks r with the pendulum upright, reference
    vector (r, 0, dr, 0) of eq. 4.27; weights of eq. 4.28. mode = lqr is the LQR baseline."""

    description = __doc__
    state_inputs = ("theta", "alpha", "dtheta", "dalpha")
    control_name, control_unit = "V", "V"
    default_q, default_r = designs.RIP.q, designs.RIP.r
    output_dependencies = _dependencies(state_inputs, "V", "theta")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, value in rp.TABLE_4_3.items():
            self.real_parameter(name, value, rip_slave.PARAMETERS[name][0], f"controller's plant model: {name}",
                                rp.RULES[name])
        for name in _MOTOR_MODEL:
            self.real_parameter(name, mg.TABLE_4_3_MOTOR[name], motor_slave.PARAMETERS[name][0],
                                f"controller's motor model: {name}", mg.RULES[name])

    V = computed(SdreController.output_u)
    e = computed(lambda self: self.r - self.theta)

    def factorization(self):
        try:
            plant = rp.RotaryPendulumParameters(**{n: getattr(self, n) for n in rp.TABLE_4_3})
            motor = mg.MotorGearboxParameters(**{n: getattr(self, n) for n in _MOTOR_MODEL},
                                              limit_voltage=False)
        except ValueError as err:
            raise SlaveError(str(err)) from None
        return lambda x: sdc.rotary_pendulum(plant, motor, x)

    def state(self) -> np.ndarray:
        return np.array([self.theta, self.alpha, self.dtheta, self.dalpha])

    def reference(self) -> np.ndarray:
        return np.array([self.r, 0.0, self.dr, 0.0])

    def reference_rate(self) -> np.ndarray:
        return np.array([self.dr, 0.0, -self.preview_omega ** 2 * self.r, 0.0])


class SdreIntegralPendubot(SdrePendubot):
    """SDRE tracking with integral action for the Pendubot (Theorem 4, section 4.1.4): the
    state is augmented with Phi, Phi' = q2 - r (eq. 3.38-3.41, 4.4), weighted by Qi in the
    cost (3.42); it removes the steady error of a constant reference under a constant
    disturbance. Other parameters as SdrePendubot (in the preview mode the integrator's known
    input -r enters z by its phasor, as the reference does)."""

    description = __doc__

    @classmethod
    def riccati_order(cls) -> int:
        return len(cls.default_q) + 1  # (Phi, x)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.real_parameter("Qi", designs.PENDUBOT_QI, None, "weight of the integral of the tracking error", NON_NEGATIVE)
        self.real_parameter("Phi_0", 0.0, "rad.s", "initial value of the integral Phi", None)
        self.real_output("Phi", "rad.s", "integral of the tracking error q2 - r (eq. 3.38); "
                         "frozen once the controller is in its safe mode")

    Phi = computed(lambda self: self.tracker.phi if self.tracker else self.Phi_0)

    def make_tracker(self):
        return IntegralAction(self.factorization(), self.design(), self.Qi, tracked=1, phi0=self.Phi_0,
                              **self.tracker_options())


class SmcPendubot(SdrePendubot):
    """Optimal sliding-mode tracking controller for the Pendubot (thesis section 3.3, 4.1.5;
    model: fmus.models.sliding_mode): regular form, the SDRE law on the reduced first block
    (weights Q1..Q3, R; mode as SdrePendubot) gives the pseudo-control v* = q2' *, and
    super-twisting (gains k1, k2 on the normalised sigma' = nu + phi) drives
    sigma = v* - q2' to zero. Output sigma is the sliding variable."""

    description = __doc__
    modes = MODES[:3]  # no preview (SlidingModeTracker says why)
    default_q, default_r = sm.DEFAULT_Q, sm.DEFAULT_R
    output_dependencies = {**SdrePendubot.output_dependencies,
                           "sigma": ("q1", "q2", "dq1", "dq2", "r", "dr")}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.real_output("sigma", "rad/s", "sliding variable v* - q2'")
        self.real_parameter("k1", sm.DEFAULT_K1, None, "super-twisting gain on |sigma|^1/2 sign(sigma)", POSITIVE)
        self.real_parameter("k2", sm.DEFAULT_K2, None, "super-twisting integral gain on sign(sigma)", POSITIVE)

    sigma = computed(lambda self: self._evaluate().get("sigma", 0.0))

    def make_tracker(self):
        design = self.design()
        return sm.SlidingModeTracker(sm.OptimalSlidingMode(
            self.plant_model(), design.q, design.r, self.k1, self.k2, **self.tracker_options()))
