# %% [markdown]
# # The paper's Fig. 7(d): RED over initial angle and frequency
#
# The relative energy dissipated (RED) over the first quarter of the sine load
# ψ = (0.9/η) sin(Ωt), on a grid of the scales' initial angle θ0 and the frequency
# ratio Ω/Ω_n (η = 5, Newtonian film), drawn as a filled contour.
#
# Run as `python examples/fig7_map.py [OUTDIR]`; the figure goes to OUTDIR (default:
# the current directory).

# %%
import sys
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import scalebeam_sym as sb

ROOT = Path(__file__).resolve().parents[1]
out_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else Path.cwd()
out_dir.mkdir(parents=True, exist_ok=True)

# %% The scene the paper check regenerates Fig. 7(d) from (its [scene] table)
panel = tomllib.loads((ROOT / "paper_check" / "scenes" / "fig7d.toml").read_text("utf-8"))
scene = sb.load_scene(panel["scene"])

# %% A 60 × 60 grid over the published panel's axes
theta0 = np.linspace(0.0, 58.5, 60)  # deg
omega_ratio = np.linspace(0.5, 2.0, 60)
res = sb.sweep(scene, vary={"theta0_deg": theta0, "omega_ratio": omega_ratio})
red = res.results["RED_quarter"]  # shape (len(theta0), len(omega_ratio))

i, j = np.unravel_index(np.nanargmax(red), red.shape)
print(f"RED_quarter on a {red.shape[0]} x {red.shape[1]} grid: {np.nanmin(red):.4g} to "
      f"{np.nanmax(red):.4g}, peak at theta0 = {theta0[i]:.1f} deg, "
      f"Omega/Omega_n = {omega_ratio[j]:.3f}")
print(f"peak: RED_quarter={float(red[i, j])!r} theta0_deg={float(theta0[i])!r} "
      f"omega_ratio={float(omega_ratio[j])!r}")

# %% The map
fig, ax = plt.subplots(figsize=(6.0, 4.5))
cs = ax.contourf(theta0, omega_ratio, red.T, levels=20, cmap="viridis")
fig.colorbar(cs, ax=ax, label="RED, first quarter cycle (–)")
ax.plot(theta0[i], omega_ratio[j], "w+", markersize=10)
ax.set_xlabel("initial scale angle θ0 (deg)")
ax.set_ylabel("frequency ratio Ω/Ω_n (–)")
ax.set_title("Fig. 7(d): RED over θ0 and Ω/Ω_n (η = 5, Newtonian)")
fig.tight_layout()
path = out_dir / "fig7_map.png"
fig.savefig(path, dpi=120)
print(f"wrote {path}")
