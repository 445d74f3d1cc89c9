"""The closed loop of a scenario's controller linearised at its trim, with the network weights
frozen at their initial values (the adaptation switched off): its eigenvalues, each named by the
states it lives on. See docs/linear-models.md.

Every call into the simulation core's internals is in :func:`_core_vector_field`, the one place to
adapt when the core's layout changes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hsavctl.analysis import modes as M


@dataclass(frozen=True)
class ClosedLoopModel:
    """x' = A x about the closed loop's state at trim (weights frozen)."""

    scenario: str
    controller: str
    A: np.ndarray
    states: tuple[str, ...]
    groups: tuple[str, ...]
    scale: np.ndarray
    residual: dict[str, float]  # the right-hand side at the linearisation point, per state (weights frozen)
    dropped: tuple[str, ...]  # states the controller kind leaves constant (not part of this loop)
    frozen_weights: bool = True
    adapted: tuple[str, ...] = ()  # the law's adapted states (State(adaptive=True)): held when frozen_weights

    @property
    def weights_text(self) -> str:
        """What became of the law's adapted states: frozen, linearised, or none to speak of."""
        if not self.adapted:
            return "none: the law adapts nothing"
        return "frozen at their initial values" if self.frozen_weights else "states (update laws linearised)"

    @property
    def modes(self) -> list[M.Mode]:
        return M.grouped_modes(self.A, list(self.states), dict(zip(self.states, self.groups, strict=True)), self.scale)

    def as_dict(self) -> dict:
        return {"scenario": self.scenario, "controller": self.controller, "states": list(self.states),
                "groups": list(self.groups), "A": self.A.tolist(), "modes": [m.as_dict() for m in self.modes],
                "residual_at_trim": self.residual,
                "network_weights": self.weights_text, "adapted_states": list(self.adapted),
                "constant_states_dropped": list(self.dropped)}


def _core_vector_field(scenario, vehicle, frozen_weights: bool = True):
    """The closed loop's right-hand side over the core's states (without the network weights when
    ``frozen_weights``: they stay at their initial values), the state at trim, and each state's
    (name, group, typical size). A law of hsavctl/law.py names its own states (``State.name``,
    ``State.mode``). Commands are held at trim (the profiles are evaluated before they start, at
    t = -1 s)."""
    from hsavctl.control import layout as L
    from hsavctl.sim import core
    from hsavctl.sim.driver import build_problem

    prob = build_problem(scenario, vehicle)
    sizes = prob.law.sizes
    idx = list(range(L.N_FIXED))
    info = [(e.label, e.mode, e.scale) for e in L.STATE.fixed]  # hsavctl/declarations.py STATE
    if not frozen_weights and sizes.ext:  # the optional block (the second-order actuators' rates)
        ext = L.STATE.variable[0]
        idx += range(sizes.ext, sizes.ext + L.N_EXT)
        info += [(x.label, ext.mode, ext.scale) for x in L.OPTIONAL.entries]
    lay = prob.states  # the law's own states (hsavctl/law.py State), named as it declares them
    for st, o, n in zip(lay.states, lay.offsets, lay.sizes, strict=True):
        if st.adaptive and frozen_weights:  # adapted parameters (network weights): held
            continue
        idx += range(sizes.law_y + o, sizes.law_y + o + n)
        scale = st.scale if st.scale is not None else st.typical
        info += [(st.name, st.mode, scale)] if n == 1 else [(f"{st.name}_{j}", st.mode, scale) for j in range(n)]
    idx_a = np.array(idx, dtype=np.int64)
    u = np.zeros(core.N_INPUT)
    u[core.U_H_CMD] = prob.ctrl[L.H_TRIM]
    u[core.U_V_CMD] = prob.ctrl[L.V_TRIM]
    dy = np.empty_like(prob.y0)
    aux = np.zeros(L.N_AUX + sizes.law_signals)
    work = np.zeros(L.N_SCRATCH)

    def rhs(x: np.ndarray) -> np.ndarray:
        y = prob.y0.copy()
        y[idx_a] = x
        core.closed_loop_rhs(prob.law, -1.0, y, u, prob.plant, prob.ctrl, dy, aux, work)
        return dy[idx_a].copy()

    assert len(info) == len(idx)
    return rhs, prob.y0[idx_a].copy(), info, tuple(st.name for st in lay.states if st.adaptive)


def linearize_closed_loop(scenario, vehicle, *, frozen_weights: bool = True) -> ClosedLoopModel:
    """Linearise the scenario's closed loop (central differences of the compiled right-hand side,
    steps 1e-6 of each state's typical size) at its initial trim: with the network weights frozen at
    their initial values, or (``frozen_weights=False``) with them as states, the update laws
    linearised too."""
    rhs, x0, info, adapted = _core_vector_field(scenario, vehicle, frozen_weights)
    names = [i[0] for i in info]
    scale = np.array([i[2] for i in info])
    n = len(x0)
    a = np.empty((n, n))
    for j in range(n):
        step = 1e-6 * scale[j]
        e = np.zeros(n)
        e[j] = step
        a[:, j] = (rhs(x0 + e) - rhs(x0 - e)) / (2.0 * step)
    f0 = rhs(x0)
    # States the controller kind never moves (their rows are zero) are constants, not dynamics.
    live = [i for i in range(n) if np.any(a[i] != 0.0)]
    dropped = tuple(names[i] for i in range(n) if i not in live)
    return ClosedLoopModel(
        scenario=scenario.name, controller=scenario.controller.kind, A=a[np.ix_(live, live)],
        states=tuple(names[i] for i in live), groups=tuple(info[i][1] for i in live), scale=scale[live],
        residual={names[i]: float(f0[i]) for i in live if not info[i][1].startswith("network ")},
        dropped=dropped,
        frozen_weights=frozen_weights, adapted=adapted)
