"""Draw docs/linear-bode-hold-velocity.png: the Bode plot of altitude / elevator at the cruise
(110,000 ft, 15,060 ft/s), of the bare plant and with the velocity held by the PI autothrottle
(LinearModel.hold_velocity), both as minimal transfer functions (docs/linear-models.md).

    python tools/bode_hold_velocity.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import hsavctl
from hsavctl.report.canvas import matplotlib_api, new_figure, paper_style, save_figure

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "linear-bode-hold-velocity.png"


def main() -> None:
    matplotlib_api()
    plant = hsavctl.linearize(110000, 15060)
    models = (("plant (throttle command fixed)", plant), ("velocity held (PI: kp 0.6, ki 0.8 1/s, 5 ft/s)",
                                                          plant.hold_velocity()))
    w = np.logspace(-5, 2, 4000)
    with paper_style():
        fig, axes = new_figure(2, 1, width_in=8.0, height_in=7.0)
        for (label, lm), style in zip(models, (dict(linewidth=2.6), dict(linewidth=1.3, linestyle="--"))):
            tf = lm.transfer_function("altitude_ft", "elevator_rad", minimal=True)
            g = tf(1j * w) * np.pi / 180.0  # ft per deg of elevator
            axes[0][0].semilogx(w, 20 * np.log10(np.abs(g)), label=label, **style)
            axes[1][0].semilogx(w, np.degrees(np.unwrap(np.angle(g))), label=label, **style)
        axes[0][0].set_ylabel("|h / delta_e| [dB of ft/deg]")
        axes[1][0].set_ylabel("phase [deg]")
        for ax in (axes[0][0], axes[1][0]):
            ax.set_xlabel("frequency [rad/s]")
            ax.grid(True, which="both", alpha=0.3)
        axes[0][0].legend(loc="best")
        fig.suptitle("Altitude / elevator at 110,000 ft, Mach 15 (minimal transfer functions)", fontweight="bold")
        print(save_figure(fig, OUT))


if __name__ == "__main__":
    main()
