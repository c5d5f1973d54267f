"""The comparison's baseline controllers as study controllers.

:mod:`smcvel_pin.experiments.compare` tunes each baseline by one stated rule from an
experiment (its gains, sliding-mode settings, motor, drive and control period). Here a
study's run plays the experiment: the options ``kv``, ``ki`` (default: the paper's), the
:class:`~smcvel_pin.control.SlidingModeGains` fields (for the rule's C and α), ``bound``
[rad/s²] and ``layer_bandwidth`` [rad/s] (the rule's free choices), with the study's
nominal motor, drive and settings. "oracle" is inverse dynamics on the run's *true*
rigid-body model. Importing this module fails when the comparison module is absent.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..control import PAPER_SLIDING_MODE_GAINS, Controller, SlidingModeGains, VelocityGains
from ..experiments.compare import Tuning, controller_factories
from ..experiments.paper import PaperExperiment
from ..model.robot import RobotModel
from .schema import BaselineOptions

if TYPE_CHECKING:
    from .controllers import ControllerContext

#: Options every baseline takes (declared, with their types and ranges, in the schema).
OPTIONS = tuple(BaselineOptions.model_fields)
_SMC = ("c", "alpha", "beta", "gamma", "delta", "switching", "law", "beta_on")


def _baseline(
    name: str, nominal: RobotModel, context: ControllerContext | None, options: dict[str, Any]
) -> Controller:
    if context is None:
        raise TypeError(f"the {name!r} baseline needs the run's context")
    gains = VelocityGains(**{k: options[k] for k in ("kv", "ki") if k in options})
    smc = SlidingModeGains(
        **{**PAPER_SLIDING_MODE_GAINS.as_dict(), **{k: options[k] for k in _SMC if k in options}}
    )
    config = PaperExperiment(
        robot=nominal.name,
        motor=context.motor,
        drive=context.drive,
        gains=gains,
        smc=smc,
        settings=context.settings,
    )
    tuning = Tuning(bound=options.get("bound"), layer_bandwidth=options.get("layer_bandwidth"))
    make = controller_factories(config, nominal, context.plant, tuning=tuning, names=[name])
    return make[name]()


def oracle(
    nominal: RobotModel, *, context: ControllerContext | None = None, **options: Any
) -> Controller:
    """Inverse dynamics on the run's true rigid-body model."""
    return _baseline("oracle", nominal, context, options)


def pi(
    nominal: RobotModel, *, context: ControllerContext | None = None, **options: Any
) -> Controller:
    """PI velocity loop with gravity compensation."""
    return _baseline("pi", nominal, context, options)


def bl_smc(
    nominal: RobotModel, *, context: ControllerContext | None = None, **options: Any
) -> Controller:
    """Boundary-layer sliding mode (Slotine & Li)."""
    return _baseline("bl-smc", nominal, context, options)


def st_smc(
    nominal: RobotModel, *, context: ControllerContext | None = None, **options: Any
) -> Controller:
    """Inverse dynamics with super-twisting in place of u_sl (Levant)."""
    return _baseline("st-smc", nominal, context, options)


def tde(
    nominal: RobotModel, *, context: ControllerContext | None = None, **options: Any
) -> Controller:
    """Time-delay estimation (Hsia & Gao; Youcef-Toumi & Ito)."""
    return _baseline("tde", nominal, context, options)


#: Study controller type -> factory.
FACTORIES = {"oracle": oracle, "pi": pi, "bl-smc": bl_smc, "st-smc": st_smc, "tde": tde}

__all__ = ["FACTORIES", "OPTIONS", "bl_smc", "oracle", "pi", "st_smc", "tde"]
