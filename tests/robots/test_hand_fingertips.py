"""``[robot] fingertips`` are the grasp's contact points (``scenarios.pizza.arm``).

The friction requirement of the grasp they make is checked against an independent
computation: a linear programme over polygonal friction cones (scipy's HiGHS), bisected on
mu. A polygon of ``N`` sides inscribed in the cone of mu is inside it and the one
circumscribed contains it, so the exact requirement lies in ``[mu_in cos(pi / N), mu_in]``
with ``mu_in`` the inscribed polygon's; no code of ``tosscatch.grasp`` is used for it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from tosscatch.cli import main
from tosscatch.config import apply_overrides
from tosscatch.grasp import min_friction
from tosscatch.robots import TOSSING_HAND_FINGERTIPS_TOOL
from tosscatch.scenarios.pizza import PizzaConfig
from tosscatch.scenarios.pizza.config import PizzaParams, make_dough
from tosscatch.scenarios.pizza.toss import make_toss_grasp

# Four fingers on a 0.07 m square, 0.03 m above the palm: not the [fingers] layout.
_TIPS = [[0.07, 0.0, 0.03], [0.0, 0.07, 0.03], [-0.07, 0.0, 0.03], [0.0, -0.07, 0.03]]
# A body wrench of the fingers on the dough [N, N m]: the weight, a push, a spin-up.
_WRENCH = np.array([1.2, -0.7, 5.5, 0.04, -0.03, 0.25])
_GAMMA = 0.005  # [m] fingers.torsional_friction's default
_SIDES = 720


def _lp_min_mu(points_dough: np.ndarray, wrench: np.ndarray, gamma: float) -> float:
    """The least mu of the inscribed polygonal cones, by bisection on LP feasibility.

    Finger i at ``p_i`` (dough frame) applies ``f_i`` (dough axes; contact normal +z) and a
    moment ``m_i`` about z: ``sum f_i = F``, ``sum p_i x f_i + m_i e_z = M``, each
    ``(f_x, f_y)`` inside the polygon of radius ``mu f_z`` and ``|m_i| <= gamma f_z``.
    """
    k = len(points_dough)
    A_eq = np.zeros((6, 4 * k))
    for i, p in enumerate(points_dough):
        c = 4 * i
        A_eq[:3, c : c + 3] = np.eye(3)
        A_eq[3:, c : c + 3] = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
        A_eq[5, c + 3] = 1.0
    a = 2.0 * math.pi * (np.arange(_SIDES) + 0.5) / _SIDES
    half = math.cos(math.pi / _SIDES)  # the inscribed polygon's faces are at mu f_z cos(pi/N)

    def feasible(mu: float) -> bool:
        rows = []
        for i in range(k):
            c = 4 * i
            for ai in a:  # cos a f_x + sin a f_y <= mu cos(pi/N) f_z
                r = np.zeros(4 * k)
                r[c : c + 3] = (math.cos(ai), math.sin(ai), -mu * half)
                rows.append(r)
            for s in (1.0, -1.0):  # +-m <= gamma f_z
                r = np.zeros(4 * k)
                r[c + 2], r[c + 3] = -gamma, s
                rows.append(r)
        res = linprog(
            np.zeros(4 * k), A_ub=np.array(rows), b_ub=np.zeros(len(rows)), A_eq=A_eq,
            b_eq=wrench, bounds=[(None, None)] * (4 * k), method="highs",
        )  # fmt: skip
        return res.status == 0

    lo, hi = 0.0, 50.0
    assert feasible(hi)
    while hi - lo > 1e-7 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


def _config(tips=None, **extra) -> PizzaConfig:
    table: dict = dict(extra)
    if tips is not None:
        table["robot"] = {"fingertips": tips}
    return apply_overrides(PizzaConfig(), table).validate()


def test_the_grasp_touches_the_dough_at_the_given_fingertips() -> None:
    cfg = _config(_TIPS)
    h = cfg.dough.thickness
    assert cfg.l_h == pytest.approx(0.03 + 0.5 * h, abs=1e-15)  # the dough lies on the tips
    dough = make_dough(cfg.dough)
    for keys in (cfg, cfg.toss_setup()):  # the configuration and the toss phase's setup
        grasp = make_toss_grasp(keys, dough)
        contacts_tool = np.einsum("ab,kb->ka", grasp.g_to, grasp.g_oc[:, :, 3])[:, :3]
        np.testing.assert_allclose(contacts_tool, _TIPS, atol=1e-15)
        # The contact normals are the palm's normal (the dough lies flat).
        np.testing.assert_allclose(grasp.g_tf[:, :3, 2], np.tile([0, 0, 1.0], (4, 1)))
    assert cfg.arm().fingertips_tool.tolist() == _TIPS


def test_the_friction_requirement_follows_the_fingertips() -> None:
    default, given = _config(), _config(_TIPS)
    h = default.dough.thickness
    mus = {}
    for name, cfg, tips in (
        ("default", default, TOSSING_HAND_FINGERTIPS_TOOL),
        ("given", given, np.array(_TIPS)),
    ):
        grasp = make_toss_grasp(cfg, make_dough(cfg.dough))
        ours = min_friction(grasp, _WRENCH, _GAMMA).mu
        points_dough = tips - np.array([0.0, 0.0, tips[0, 2] + 0.5 * h])  # on the lower face
        mu_in = _lp_min_mu(points_dough, _WRENCH, _GAMMA)
        assert mu_in * math.cos(math.pi / _SIDES) * (1 - 1e-5) <= ours <= mu_in * (1 + 1e-5)
        mus[name] = ours
    # The layouts differ enough that the requirement moves well beyond both tolerances.
    assert abs(mus["given"] - mus["default"]) > 0.05 * mus["default"]


def test_rodyman_takes_fingertips_too() -> None:
    params = apply_overrides(PizzaParams(), {"robot": {"fingertips": _TIPS}}).validate()
    grasp = make_toss_grasp(params, make_dough(params.dough))
    assert grasp.k == 4
    assert params.arm().name.startswith("rodyman") or params.robot.name == "rodyman"


@pytest.mark.parametrize(
    ("table", "expected"),
    [
        ("fingertips = [[0.05, 0.0, 0.02], [0.0, 0.05, 0.03], [-0.05, 0.0, 0.02]]",
         "error: robot.fingertips: must all have the same z"),
        ("fingertips = [[0.2, 0.0, 0.02], [0.0, 0.05, 0.02], [-0.05, 0.0, 0.02]]",
         "error: robot.fingertips[0]: is 0.2 m from the palm's normal, outside the dough"),
        ("fingertips = [[0.05, 0.0, -0.01], [0.0, 0.05, -0.01], [-0.05, 0.0, -0.01]]",
         "error: robot.fingertips: z must be >= 0"),
        ("fingertips = [[0.05, 0.0, 0.02], [-0.05, 0.0, 0.02]]",
         "error: robot.fingertips: the 2 soft-finger contacts do not fix the dough"),
        ("fingertips = [[0.05, 0.0, 0.02], [0.0, 0.05, 0.02], [-0.05, 0.0, 0.02]]\n"
         "[fingers]\ncount = 4", "error: fingers.count: the grasp's contacts are robot"),
        ("fingertips = [[0.05, 0.0, 0.02], [0.0, 0.05, 0.02], [-0.05, 0.0, 0.02]]\n"
         "[l_h]", None),
    ],
)  # fmt: skip
def test_bad_fingertips_are_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], table: str, expected: str | None
) -> None:
    if expected is None:  # an l_h that disagrees with the fingertips
        toml = "l_h = 0.04\n[robot]\n" + table.split("\n")[0] + "\n"
        expected = "error: l_h: is set by robot.fingertips to z + dough.thickness / 2 = 0.025 m"
    else:
        toml = "[robot]\n" + table + "\n"
    (tmp_path / "c.toml").write_text(toml)
    for command in ("pizza", "toss"):
        out = tmp_path / command
        assert main([command, "--config", str(tmp_path / "c.toml"), "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and err.startswith(expected), err
        assert not out.exists()
