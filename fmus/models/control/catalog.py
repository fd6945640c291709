"""The catalog of control laws: name -> how to build the law for its plant, and its modes.

Each :class:`LawEntry` knows its plant, the modes it offers, its default weights and the
default controller model (the appendix F Pendubot, Table 4.3's rotary pendulum and SRV02);
:meth:`LawEntry.build` makes the law. The controller FMUs, the benchmarks, the reports and
the tests build their laws here.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Any, Callable

from .. import motor_gearbox as mg
from .. import pendubot as pb
from .. import rotary_pendulum as rp
from .. import designs, sdc
from .integral_action import IntegralAction
from .law import Law
from .modes import Mode
from .riccati import Design
from .sliding_mode import MODES as SLIDING_MODES, OptimalSlidingMode
from .tracker import Tracker

RotaryPendulumModel = tuple[rp.RotaryPendulumParameters, mg.MotorGearboxParameters]


@dataclass(frozen=True)
class LawEntry:
    """One law of the catalog.

    Attributes
    ----------
    name : str
        The catalog's key.
    plant : str
        The plant the law controls.
    modes : tuple of Mode
        The modes the law offers.
    design : Design
        The default weights.
    default_model : callable
        The default controller model of the plant.
    make : callable
        ``make(model, design, mode, **options)`` -> the law.
    """

    name: str
    plant: str
    modes: tuple[Mode, ...]
    design: Design
    default_model: Callable[[], Any]
    make: Callable[..., Law]

    def build(self, mode: Mode | int | str = Mode.ONLINE, model: Any = None, design: Design | None = None,
              **options) -> Law:
        """The law in ``mode`` for the controller model and weights (the defaults if None).

        Parameters
        ----------
        mode : Mode, int or str
            The mode (a :class:`Mode`, its integer or its label).
        model : optional
            The controller's plant model (PendubotParameters; for the rotary pendulum a pair
            (RotaryPendulumParameters, MotorGearboxParameters)); default :attr:`default_model`.
        design : Design, optional
            The weights; default :attr:`design`.
        **options
            The law's other parameters (the tracker's max_substep, min_controllability,
            p_max, preview_omega, p_initial, online_speed; integral action's qi, phi0; the
            sliding mode's k1, k2, w0).

        Raises
        ------
        ValueError
            If the law does not offer ``mode``, or a parameter is refused by the law.
        ControllerFailure
            If the law cannot be designed at the operating point.
        """
        mode = Mode.parse(mode)
        if mode not in self.modes:
            offered = ", ".join(f"{m.value} ({m.label})" for m in self.modes)
            raise ValueError(f"law {self.name!r}: mode {mode.value} ({mode.label}) refused: "
                             f"it offers {offered}")
        return self.make(self.default_model() if model is None else model,
                         self.design if design is None else design, mode, **options)


def _pendubot_sdre(model: pb.PendubotParameters, design: Design, mode: Mode, **options) -> Tracker:
    return Tracker(partial(sdc.pendubot, model), design, mode=mode, **options)


def _pendubot_integral(model: pb.PendubotParameters, design: Design, mode: Mode,
                       qi: float = designs.PENDUBOT_QI, phi0: float = 0.0, **options) -> IntegralAction:
    return IntegralAction(partial(sdc.pendubot, model), design, qi, tracked=1, phi0=phi0, mode=mode, **options)


def _pendubot_sliding(model: pb.PendubotParameters, design: Design, mode: Mode, **options) -> OptimalSlidingMode:
    return OptimalSlidingMode(model, design, mode=mode, **options)


def _rip_sdre(model: RotaryPendulumModel, design: Design, mode: Mode, **options) -> Tracker:
    return Tracker(partial(sdc.rotary_pendulum, *model), design, mode=mode, **options)


def _rip_model() -> RotaryPendulumModel:
    return rp.RotaryPendulumParameters.table_4_3(), mg.MotorGearboxParameters.table_4_3()


LAWS: dict[str, LawEntry] = {entry.name: entry for entry in (
    LawEntry("pendubot_sdre", "Pendubot", tuple(Mode), designs.PENDUBOT,
             pb.PendubotParameters.appendix_f, _pendubot_sdre),
    LawEntry("pendubot_sdre_integral", "Pendubot", tuple(Mode), designs.PENDUBOT,
             pb.PendubotParameters.appendix_f, _pendubot_integral),
    LawEntry("pendubot_sliding_mode", "Pendubot", SLIDING_MODES, designs.PENDUBOT_FIRST_BLOCK,
             pb.PendubotParameters.appendix_f, _pendubot_sliding),
    LawEntry("rip_sdre", "RotaryPendulum+SRV02", tuple(Mode), designs.RIP, _rip_model, _rip_sdre),
)}
