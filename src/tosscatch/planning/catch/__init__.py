"""The optimal catch (Satici Sec. V): translation with free final time, rotation on SO(3).

Build a :class:`CatchProblem` (a :class:`ToolState`, a :class:`FlightPrediction`, weights,
the offset ``l_h``, an optional :class:`Workspace`), solve it with :func:`plan_catch`, sample
the :class:`CatchPlan`. The two parts can be solved on their own:
:func:`solve_translation` (closed form) and :func:`solve_rotation` (a
:class:`RotationProblem`, Taylor-series shooting).
"""

from tosscatch.planning.catch.approach import Approach as Approach
from tosscatch.planning.catch.approach import ApproachClearance as ApproachClearance
from tosscatch.planning.catch.approach import approach_clearance as approach_clearance
from tosscatch.planning.catch.flight import CatchTarget as CatchTarget
from tosscatch.planning.catch.flight import FlightPrediction as FlightPrediction
from tosscatch.planning.catch.flight import ToolState as ToolState
from tosscatch.planning.catch.flight import Workspace as Workspace
from tosscatch.planning.catch.plan import CatchPlan as CatchPlan
from tosscatch.planning.catch.plan import PlanSample as PlanSample
from tosscatch.planning.catch.plan import PlanSamples as PlanSamples
from tosscatch.planning.catch.plan import plan_catch as plan_catch
from tosscatch.planning.catch.problem import CATCH_MODES as CATCH_MODES
from tosscatch.planning.catch.problem import STATUSES as STATUSES
from tosscatch.planning.catch.problem import BoundSide as BoundSide
from tosscatch.planning.catch.problem import CatchMode as CatchMode
from tosscatch.planning.catch.problem import CatchProblem as CatchProblem
from tosscatch.planning.catch.problem import FailedCheck as FailedCheck
from tosscatch.planning.catch.problem import PlanStatus as PlanStatus
from tosscatch.planning.catch.problem import TfBound as TfBound
from tosscatch.planning.catch.residuals import plan_residuals as plan_residuals
from tosscatch.planning.catch.rotation import RotationProblem as RotationProblem
from tosscatch.planning.catch.rotation import RotationSolution as RotationSolution
from tosscatch.planning.catch.rotation import solve_rotation as solve_rotation
from tosscatch.planning.catch.rotation_envelope import ENVELOPE as ENVELOPE
from tosscatch.planning.catch.rotation_envelope import envelope_violation as envelope_violation
from tosscatch.planning.catch.rotation_envelope import sample_envelope as sample_envelope
from tosscatch.planning.catch.rotation_reference import solve_rotation_bvp as solve_rotation_bvp
from tosscatch.planning.catch.translation import TranslationSolution as TranslationSolution
from tosscatch.planning.catch.translation import admissible_window as admissible_window
from tosscatch.planning.catch.translation import solve_translation as solve_translation
from tosscatch.planning.catch.translation import translation_cost as translation_cost
