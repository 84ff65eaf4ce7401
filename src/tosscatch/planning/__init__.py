"""Planning: the optimal catch (Satici Sec. V)."""

from tosscatch.planning.catch_flight import FlightPrediction as FlightPrediction
from tosscatch.planning.catch_flight import ToolState as ToolState
from tosscatch.planning.catch_flight import Workspace as Workspace
from tosscatch.planning.catch_plan import STATUSES as STATUSES
from tosscatch.planning.catch_plan import CatchPlan as CatchPlan
from tosscatch.planning.catch_plan import CatchProblem as CatchProblem
from tosscatch.planning.catch_plan import PlanSample as PlanSample
from tosscatch.planning.catch_plan import plan_catch as plan_catch
from tosscatch.planning.catch_rotation import RotationSolution as RotationSolution
from tosscatch.planning.catch_rotation import solve_rotation as solve_rotation
from tosscatch.planning.catch_translation import TranslationSolution as TranslationSolution
from tosscatch.planning.catch_translation import solve_translation as solve_translation
