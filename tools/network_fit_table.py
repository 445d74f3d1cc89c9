"""Print the relative RMS error of the nominal least-squares network fit for a range of widths and
for each centre layout (the tables of docs/design-choices.md).

    python tools/network_fit_table.py
"""

from __future__ import annotations

from pathlib import Path

import yaml

from hsavctl.config.schema import Networks
from hsavctl.control.weights import _build_networks
from hsavctl.vehicle.params import Vehicle, pack
from hsavctl.vehicle.trim import trim

ROOT = Path(__file__).resolve().parents[1]
NODES = {"gf1": 41, "g1": 201, "gf3": 41, "g3": 5}
WIDTHS = (0.4, 0.6, 1.0, 1.2, 1.5)


def main() -> None:
    vehicle = Vehicle.model_validate(yaml.safe_load((ROOT / "configs/vehicles/winged-cone.yaml").read_text()))
    p = pack(vehicle)
    tr = trim(p, 110000.0, 15060.0, 0.0)
    print("| width | " + " | ".join(f"{n} ({k})" for n, k in NODES.items()) + " |")
    print("|---|" + "---|" * len(NODES))
    for w in WIDTHS:
        row = []
        for name in NODES:
            ns = _build_networks(Networks(**{name: {"width": w}}), p, tr)
            row.append(f"{ns.fit_rms[name]:.1e}")
        print(f"| {w} | " + " | ".join(row) + " |")
    print()
    print("| layout | " + " | ".join(NODES) + " |")
    print("|---|" + "---|" * len(NODES))
    for layout in ("sobol", "grid", "diagonal"):
        ns = _build_networks(Networks(centres=layout), p, tr)
        print(f"| `{layout}` | " + " | ".join(f"{ns.fit_rms[n]:.1e}" for n in NODES) + " |")


if __name__ == "__main__":
    main()
