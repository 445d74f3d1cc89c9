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


class AdditiveTableau(NamedTuple):
    """An additive (IMEX) Runge-Kutta pair for y' = f_E(y) + f_I(y): the explicit stage
    coefficients ``a_explicit`` (strictly lower triangular), the implicit ones ``a_implicit``
    (an ESDIRK: lower triangular, a_11 = 0, a_ii = ``gamma`` after), shared weights ``b`` and
    nodes ``c``, the error weights ``b_error`` (b minus the embedded weights), the orders."""

    a_explicit: np.ndarray  # (s, s)
    a_implicit: np.ndarray  # (s, s)
    b: np.ndarray  # (s,)
    b_error: np.ndarray  # (s,)
    c: np.ndarray  # (s,)
    gamma: float
    order: int
    embedded_order: int


def _additive(a_explicit: list[list[float]], a_implicit: list[list[float]], b_embedded: list[float],
              order: int) -> AdditiveTableau:
    """The record of a stiffly accurate ESDIRK pair (its last implicit row is b) with an explicit
    partner: rows 1.. of each triangle, the first row being 0."""
    s = len(b_embedded)
    ae, ai = np.zeros((s, s)), np.zeros((s, s))
    for i, row in enumerate(a_explicit):
        ae[i + 1, : len(row)] = row
    for i, row in enumerate(a_implicit):
        ai[i + 1, : len(row)] = row
    b = ai[-1].copy()
    return AdditiveTableau(a_explicit=ae, a_implicit=ai, b=b, b_error=b - np.array(b_embedded), c=ae.sum(axis=1),
                           gamma=float(ai[1, 1]), order=order, embedded_order=order - 1)


# Kennedy & Carpenter, "Additive Runge-Kutta schemes for convection-diffusion-reaction equations",
# Appl. Numer. Math. 44 (2003) 139-181: ARK3(2)4L[2]SA (tables in its appendix C.1): an L-stable,
# stiffly accurate ESDIRK with gamma = 0.4359 and its explicit partner, third order, embedded second.
_G324 = 1767732205903.0 / 4055673282236.0
_B324 = [1471266399579.0 / 7840856788654.0, -4482444167858.0 / 7529755066697.0,
         11266239266428.0 / 11593286722821.0, _G324]
ARK324 = _additive(
    [[1767732205903.0 / 2027836641118.0],
     [5535828885825.0 / 10492691773637.0, 788022342437.0 / 10882634858940.0],
     [6485989280629.0 / 16251701735622.0, -4246266847089.0 / 9704473918619.0,
      10755448449292.0 / 10357097424841.0]],
    [[_G324, _G324],
     [2746238789719.0 / 10658868560708.0, -640167445237.0 / 6845629431997.0, _G324],
     _B324],
    [2756255671327.0 / 12835298489170.0, -10771552573575.0 / 22201958757719.0,
     9247589265047.0 / 10645013368117.0, 2193209047091.0 / 5459859503100.0],
    3)

# The same paper's ARK4(3)6L[2]SA (appendix C.2): gamma = 1/4, fourth order, embedded third.
_B436 = [82889.0 / 524892.0, 0.0, 15625.0 / 83664.0, 69875.0 / 102672.0, -2260.0 / 8211.0, 0.25]
ARK436 = _additive(
    [[0.5],
     [13861.0 / 62500.0, 6889.0 / 62500.0],
     [-116923316275.0 / 2393684061468.0, -2731218467317.0 / 15368042101831.0,
      9408046702089.0 / 11113171139209.0],
     [-451086348788.0 / 2902428689909.0, -2682348792572.0 / 7519795681897.0,
      12662868775082.0 / 11960479115383.0, 3355817975965.0 / 11060851509271.0],
     [647845179188.0 / 3216320057751.0, 73281519250.0 / 8382639484533.0, 552539513391.0 / 3454668386233.0,
      3354512671639.0 / 8306763924573.0, 4040.0 / 17871.0]],
    [[0.25, 0.25],
     [8611.0 / 62500.0, -1743.0 / 31250.0, 0.25],
     [5012029.0 / 34652500.0, -654441.0 / 2922500.0, 174375.0 / 388108.0, 0.25],
     [15267082809.0 / 155376265600.0, -71443401.0 / 120774400.0, 730878875.0 / 902184768.0,
      2285395.0 / 8070912.0, 0.25],
     _B436],
    [4586570599.0 / 29645900160.0, 0.0, 178811875.0 / 945068544.0, 814220225.0 / 1159782912.0,
     -3700637.0 / 11593932.0, 61727.0 / 225920.0],
    4)

INTEGRATOR_ARK324 = 3  # Kennedy-Carpenter ARK3(2)4L[2]SA, IMEX with the stiff linear decays implicit
INTEGRATOR_ARK436 = 4  # Kennedy-Carpenter ARK4(3)6L[2]SA, likewise
ADDITIVE = {INTEGRATOR_ARK324: ARK324, INTEGRATOR_ARK436: ARK436}

# Bogacki & Shampine, "A 3(2) pair of Runge-Kutta formulas", Appl. Math. Lett. 2 (1989) 321-325:
# explicit, first same as last (3 evaluations a step), the real stability interval [-2.51, 0].
# Run by the same core as the additive pairs, with no state split (its implicit triangle is its
# explicit one, so no stage is implicit).
_BS3_A = [[0.5], [0.0, 0.75], [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0]]
BS3 = _additive(_BS3_A, _BS3_A, [7.0 / 24.0, 0.25, 1.0 / 3.0, 0.125], 3)._replace(gamma=0.0)
INTEGRATOR_BS3 = 5
ADDITIVE[INTEGRATOR_BS3] = BS3
