"""The pizza scenario (Satici Sec. VII) as a pipeline of phases: toss, flight, absorb, catch.

Modules: :mod:`.config` (parameters, ranges, the one validation), :mod:`.statuses` (every
status and the headline rule), one module per phase (:mod:`.toss` (the paper's),
:mod:`.planned_toss` with :mod:`.brake` (the default), :mod:`.flight`, :mod:`.absorb`,
:mod:`.catch`; :mod:`.separation`: the hand's brake before the first catch plan),
:mod:`.pipeline` (:func:`run_pizza`), :mod:`.result`, :mod:`.serialise` (the run folder)
and :mod:`.paper` (the comparison with the paper).
"""

from tosscatch.scenarios.pizza.catch import CatchResult as CatchResult
from tosscatch.scenarios.pizza.config import CameraParams as CameraParams
from tosscatch.scenarios.pizza.config import CatchParams as CatchParams
from tosscatch.scenarios.pizza.config import PizzaConfig as PizzaConfig
from tosscatch.scenarios.pizza.config import PizzaParams as PizzaParams
from tosscatch.scenarios.pizza.config import make_dough as make_dough
from tosscatch.scenarios.pizza.config import paper_preset as paper_preset
from tosscatch.scenarios.pizza.flight import FlightResult as FlightResult
from tosscatch.scenarios.pizza.paper import PAPER as PAPER
from tosscatch.scenarios.pizza.pipeline import run_pizza as run_pizza
from tosscatch.scenarios.pizza.result import PizzaResult as PizzaResult
from tosscatch.scenarios.pizza.serialise import summary_of as summary_of
from tosscatch.scenarios.pizza.statuses import RunStatus as RunStatus
from tosscatch.scenarios.pizza.toss import TossResult as TossResult
from tosscatch.scenarios.pizza.toss import run_toss as run_toss
