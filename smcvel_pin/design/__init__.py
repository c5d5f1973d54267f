"""From uncertainty bounds to gains: bound estimation (eqs. 33-34), gain design, verification.

- :func:`estimate_bounds` (:mod:`.bounds`): α₁, β₁, γ₁ of eq. (33) from the exact modelling
  error f (:mod:`.modelling_error`) over true plants of an uncertainty set specified as for
  the robustness studies (:mod:`.uncertainty`, :func:`design_study`) and motions along the
  reference inside a tube of tracking errors; an LP fit, eq. (34)'s derivative, a held-back
  check and a worst-case search.
- :func:`design_gains` (:mod:`.gains`): α, β, γ with a margin, eq. (52)'s p, the surface
  slope C, and the smallest boundary layer δ whose sampled loop (:mod:`.loop`, python-control)
  has the required gain and phase margins over the set; :func:`assess_gains` checks any gains.
- :func:`save_design` / :func:`load_design` (:mod:`.files`): ``design.json``;
  :func:`loop_figure` (:mod:`.figures`); :func:`verify_designs` (:mod:`.verify`): studies of
  the designed gains against the paper's.
"""

from .assessment import Assessment, Corner, Requirements, assess_gains
from .bounds import Tube, UncertaintyBounds, WorstCase, estimate_bounds
from .figures import loop_figure, save_loop_figure
from .files import DesignedGains, DesignFileError, load_design, load_designs, save_design
from .gains import GainDesign, InfeasibleDesignError, design_gains
from .loop import LoopGains, Margins, boundary_layer_margins, loop_margins, loop_transfer
from .modelling_error import ErrorSample, ModellingError
from .report import DesignRun, design_text, run_design
from .uncertainty import PlantFamily, TruePlant, design_study, plant_family
from .verify import Verification, verification_table, verify_designs

__all__ = [
    "Assessment",
    "Corner",
    "DesignFileError",
    "DesignRun",
    "DesignedGains",
    "ErrorSample",
    "GainDesign",
    "InfeasibleDesignError",
    "LoopGains",
    "Margins",
    "ModellingError",
    "PlantFamily",
    "Requirements",
    "TruePlant",
    "Tube",
    "UncertaintyBounds",
    "Verification",
    "WorstCase",
    "assess_gains",
    "boundary_layer_margins",
    "design_gains",
    "design_study",
    "design_text",
    "estimate_bounds",
    "load_design",
    "load_designs",
    "loop_figure",
    "loop_margins",
    "loop_transfer",
    "plant_family",
    "run_design",
    "save_design",
    "save_loop_figure",
    "verification_table",
    "verify_designs",
]
