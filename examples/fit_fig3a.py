# %% [markdown]
# # Fitting the published Fig. 3(a) curves
#
# The authors' m = 1.25 moment curves at ψ̇ = 0.5 and 1 rad/s
# (`paper_check/published_data/fig3a_m125.csv`) are fitted for the Carreau index m and
# the time constant Λ of the `ramp_carreau` scene, from m = 0.5, Λ = 0.2 s. The fit gives
# back the scripts' m = 1.25 and Λ = 0.05 s.
#
# Run as `python examples/fit_fig3a.py [OUTDIR]`; the figure goes to OUTDIR (default:
# the current directory).

# %%
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import scalebeam_sym as sb

ROOT = Path(__file__).resolve().parents[1]
out_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else Path.cwd()
out_dir.mkdir(parents=True, exist_ok=True)

# %% The fit
data = ROOT / "paper_check" / "published_data" / "fig3a_m125.csv"
fit = sb.fit("ramp_carreau", str(data), ["m", "Lambda"], start={"m": 0.5, "Lambda": 0.2})
print(", ".join(f"{n} = {fit.estimates[n]:.10g} ± {fit.standard_errors[n]:.2g}"
                + (f" {fit.units[n]}" if fit.units.get(n, "1") != "1" else "") for n in fit.free)
      + f" (residual RMS {fit.residual_rms:.3g}, converged: {fit.converged})")
print(f"estimates: m={fit.estimates['m']!r} Lambda={fit.estimates['Lambda']!r}")

# %% Data and fitted curve at each rate
psi = np.asarray(fit.data["psi"])
mbar = np.asarray(fit.data["Mbar"])
rate = np.asarray(fit.data["psidot"])
fitted = np.asarray(fit.fitted)
fig, ax = plt.subplots(figsize=(6.0, 4.5))
for r in np.unique(rate):
    k = rate == r
    order = np.argsort(psi[k])
    line, = ax.plot(psi[k][order], fitted[k][order], label=f"fit, ψ̇ = {r:g} rad/s")
    ax.plot(psi[k][::4], mbar[k][::4], "o", mfc="none", color=line.get_color(),
            label=f"published, ψ̇ = {r:g} rad/s")
ax.set_xlabel("curvature ψ (rad)")
ax.set_ylabel("normalized moment M̄ (–)")
ax.set_title(f"Fig. 3(a) fitted: m = {fit.estimates['m']:.4g}, "
             f"Λ = {fit.estimates['Lambda']:.4g} s")
ax.legend()
fig.tight_layout()
path = out_dir / "fit_fig3a.png"
fig.savefig(path, dpi=120)
print(f"wrote {path}")
