# %% [markdown]
# # A film with memory: loops at three Deborah numbers, loss factor against frequency
#
# `[fluid] lambda_M` gives the trapped film a Maxwell stress (relaxation time λ_M,
# modulus μ0/λ_M). On a sine at Ω = Ω_n the film's loop is drawn for λ_M = 0 (the
# viscous film) and for Deborah numbers De = λ_M Ω of about 0.1, 1 and 10; the loss
# factor is swept against Ω/Ω_n with and without memory (the memory's loss peaks near
# λ_M Ω = 1 and falls after it, where the film stores what it no longer dissipates).
#
# Run as `python examples/film_memory.py [OUTDIR]`; the figure goes to OUTDIR (default:
# the current directory).

# %%
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import scalebeam_sym as sb

out_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else Path.cwd()
out_dir.mkdir(parents=True, exist_ok=True)
sine = {"kind": "sine", "omega_ratio": 1.0}
fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))

# %% The film's loop at Omega = Omega_n
for lam in (0.0, 0.05, 0.5, 5.0):
    r = sb.run({"fluid": {"lambda_M": lam}, "load": sine})
    loop = r.tables["loop"]
    left.plot(loop["psi"], loop["Mbar_fluid"], label=f"De = {r.scalars.get('De', 0.0):.2g}")

# %% The loss factor against Omega/Omega_n, with and without memory
ratios = np.geomspace(0.1, 10, 9)
for lam in (0.0, 0.5):
    s = sb.sweep({"fluid": {"lambda_M": lam}, "load": sine}, vary={"omega_ratio": ratios})
    eta = np.asarray(s.results["loss_factor"])
    right.loglog(ratios, eta, "o-", label=f"lambda_M = {lam} s")
    if lam:
        peak = float(ratios[int(np.argmax(eta))])
        print(f"with lambda_M = {lam} s the loss factor peaks at Omega/Omega_n = {peak:.3g}")
        print(f"peak: omega_ratio={peak!r} loss_factor={float(eta.max())!r}")

left.set(xlabel="psi (rad)", ylabel="the film's Mbar", title="the film's loop, Omega = Omega_n")
right.set(xlabel="Omega/Omega_n", ylabel="loss factor", title="loss factor of the beam")
left.legend()
right.legend()
fig.tight_layout()
png = out_dir / "film_memory.png"
fig.savefig(png, dpi=110)
print(f"wrote {png}")
