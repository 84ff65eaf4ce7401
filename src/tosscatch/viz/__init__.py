"""Figures of both papers (matplotlib, imported lazily) and the offline 3D animation."""

from tosscatch.viz.animation import write_animation as write_animation
from tosscatch.viz.paddle_figures import write_paddle_figures as write_paddle_figures
from tosscatch.viz.pizza_figures import fig2a_toss as fig2a_toss
from tosscatch.viz.pizza_figures import fig2b_catch as fig2b_catch
