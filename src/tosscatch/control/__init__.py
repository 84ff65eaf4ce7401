"""tosscatch.control."""

from tosscatch.control.toss import TossCommand as TossCommand
from tosscatch.control.toss import TossController as TossController
