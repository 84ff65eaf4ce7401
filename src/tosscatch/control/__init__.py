"""Controllers: the toss (Satici Sec. VI-A) and the catch on SE(3) (Sec. VI-B)."""

from tosscatch.control.catch import CatchCommand as CatchCommand
from tosscatch.control.catch import CatchGains as CatchGains
from tosscatch.control.catch import CatchReference as CatchReference
from tosscatch.control.catch import catch_torque as catch_torque
from tosscatch.control.toss import TossCommand as TossCommand
from tosscatch.control.toss import TossController as TossController
