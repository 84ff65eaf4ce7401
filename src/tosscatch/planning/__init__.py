"""Planning: the optimal catch (Satici Sec. V, :mod:`.catch`); the toss planner is
:mod:`.toss`."""

from tosscatch.planning.catch import CATCH_MODES as CATCH_MODES
from tosscatch.planning.catch import STATUSES as STATUSES
from tosscatch.planning.catch import Approach as Approach
from tosscatch.planning.catch import ApproachClearance as ApproachClearance
from tosscatch.planning.catch import CatchMode as CatchMode
from tosscatch.planning.catch import CatchPlan as CatchPlan
from tosscatch.planning.catch import CatchProblem as CatchProblem
from tosscatch.planning.catch import FailedCheck as FailedCheck
from tosscatch.planning.catch import FlightPrediction as FlightPrediction
from tosscatch.planning.catch import PlanSample as PlanSample
from tosscatch.planning.catch import PlanSamples as PlanSamples
from tosscatch.planning.catch import RotationProblem as RotationProblem
from tosscatch.planning.catch import RotationSolution as RotationSolution
from tosscatch.planning.catch import TfBound as TfBound
from tosscatch.planning.catch import ToolState as ToolState
from tosscatch.planning.catch import TranslationSolution as TranslationSolution
from tosscatch.planning.catch import Workspace as Workspace
from tosscatch.planning.catch import plan_catch as plan_catch
from tosscatch.planning.catch import solve_rotation as solve_rotation
from tosscatch.planning.catch import solve_translation as solve_translation
from tosscatch.planning.catch import translation_cost as translation_cost
