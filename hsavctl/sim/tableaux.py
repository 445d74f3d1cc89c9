"""Butcher tableaux of the integrators, as named records, and the array layout the core reads."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Tableau(NamedTuple):
    """An explicit Runge-Kutta pair: y_{n+1} = y_n + h sum_j b_j k_j, k_i = f(t + c_i h,
    y_n + h sum_j a_ij k_j); the error estimate h sum_j b_error_j k_j (b minus the embedded
    weights); dense output b_i(theta) = sum_m dense[i, m] theta^(m+1) (empty where none)."""

    a: np.ndarray  # (s, s), strictly lower triangular
    b: np.ndarray  # (s,)
    b_error: np.ndarray  # (s,)
    c: np.ndarray  # (s,) nodes, c_i = sum_j a_ij
    dense: np.ndarray  # (s, m) or (0, 0)


def tableau(t: np.ndarray, dense: np.ndarray | None = None) -> Tableau:
    """The named record of a (9, 7) pair array (see :func:`_embedded_rk54`)."""
    a = np.zeros((7, 7))
    a[:7] = t[:7]
    return Tableau(a=a, b=t[6].copy(), b_error=t[7].copy(), c=t[8].copy(),
                   dense=np.zeros((0, 0)) if dense is None else dense)


INTEGRATOR_RK4 = 0  # classical RK4, fixed step
INTEGRATOR_DOPRI5 = 1  # Dormand-Prince 5(4), adaptive step with error control
INTEGRATOR_TSIT5 = 2  # Tsitouras 5(4), adaptive step with error control


def _embedded_rk54(a_rows: list[list[float]], e: list[float]) -> np.ndarray:
    """A 7-stage first-same-as-last 5(4) pair as one (9, 7) array: rows 0-6 the stage
    coefficients a_ij (row 6 = the weights b_j, FSAL), row 7 the error weights e_j (b_j minus
    the embedded weights), row 8 the nodes c_i = sum_j a_ij."""
    t = np.zeros((9, 7))
    for i, row in enumerate(a_rows):
        t[i + 1, : len(row)] = row
    t[7] = e
    t[8] = t[:7].sum(axis=1)
    return t


# Dormand-Prince 5(4) (Hairer, Norsett & Wanner, Solving ODEs I, table 5.2).
_DOPRI5 = _embedded_rk54(
    [[1.0 / 5.0],
     [3.0 / 40.0, 9.0 / 40.0],
     [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
     [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0],
     [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
     [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0]],
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0])


def _tsit5() -> np.ndarray:
    """Tsitouras 5(4) (Ch. Tsitouras, "Runge-Kutta pairs of order 5(4) satisfying only the first
    column simplifying assumption", Comput. Math. Appl. 62 (2011) 770-775, table 1). The paper
    gives a_ij for j >= 2; a_i1 follows from c_i = sum_j a_ij."""
    c = [0.161, 0.327, 0.9, 0.9800255409045097, 1.0]
    rows = [[0.0],
            [0.0, 0.3354806554923570],
            [0.0, -6.359448489975075, 4.362295432869581],
            [0.0, -11.74888356406283, 7.495539342889836, -0.09249506636175525],
            [0.0, -12.92096931784711, 8.159367898576159, -0.07158497328140100, -0.02826905039406838],
            [0.09646076681806523, 0.01, 0.4798896504144996, 1.379008574103742, -3.290069515436081,
             2.324710524099774]]
    for row, ci in zip(rows[:-1], c, strict=True):  # the last row is b, given in full
        row[0] = ci - sum(row[1:])
    e = [-0.00178001105222577714, -0.0008164344596567469, 0.007880878010261995, -0.1447110071732629,
         0.5823571654525552, -0.45808210592918697, 1.0 / 66.0]
    return _embedded_rk54(rows, e)


_TSIT5 = _tsit5()

# Tsitouras' continuous extension (same paper): y(t + theta h) = y + h sum_i b_i(theta) k_i with
# b_i(theta) = r_i1 theta + r_i2 theta^2 + r_i3 theta^3 + r_i4 theta^4, of order 4, using the seven
# stages the step has computed anyway; b_i(1) = b_i. Row i holds r_i1..r_i4.
_TSIT5_DENSE = np.array([
    [1.0, -2.763706197274826, 2.9132554618219126, -1.0530884977290216],
    [0.0, 0.13169999999999998, -0.2234, 0.1017],
    [0.0, 3.9302962368947516, -5.941033872131505, 2.490627285651253],
    [0.0, -12.411077166933676, 30.33818863028232, -16.548102889244902],
    [0.0, 37.50931341651104, -88.1789048947664, 47.37952196281928],
    [0.0, -27.896526289197286, 65.09189467479366, -34.87065786149661],
    [0.0, 1.5, -4.0, 2.5]])
# Indexed by integrator - 1 in the core.
_RK54_TABLEAUX = np.stack([_DOPRI5, _TSIT5])

DOPRI5 = tableau(_DOPRI5)
TSIT5 = tableau(_TSIT5, _TSIT5_DENSE)
TABLEAUX = {"dopri5": DOPRI5, "tsit5": TSIT5}
