"""The papers' scenarios end to end, every assumed parameter stated in a frozen config."""

from tosscatch.scenarios.paddle import PaddleConfig as PaddleConfig
from tosscatch.scenarios.paddle import PaddleRun as PaddleRun
from tosscatch.scenarios.paddle import run_paddle as run_paddle
from tosscatch.scenarios.pizza import PizzaConfig as PizzaConfig
from tosscatch.scenarios.pizza import PizzaParams as PizzaParams
from tosscatch.scenarios.pizza import PizzaResult as PizzaResult
from tosscatch.scenarios.pizza import TossResult as TossResult
from tosscatch.scenarios.pizza import run_pizza as run_pizza
from tosscatch.scenarios.pizza import run_toss as run_toss
