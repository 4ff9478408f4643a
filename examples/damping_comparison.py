# %% [markdown]
# # Damping mechanisms side by side
#
# `sb.compare()` runs the built-in comparison set: the trapped Carreau film at
# m = 0.75, 1 and 1.25 and the dry scaled beam with a Kelvin–Voigt substrate whose τ_B
# is tuned to the Newtonian film's loss factor at Ω = Ω_n. The figure shows each
# mechanism's loss factor against the frequency ratio and against the amplitude.
#
# Run as `python examples/damping_comparison.py [OUTDIR]`; the figure goes to OUTDIR
# (default: the current directory).

# %%
import sys
from pathlib import Path

import matplotlib.pyplot as plt

import scalebeam_sym as sb

out_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else Path.cwd()
out_dir.mkdir(parents=True, exist_ok=True)

# %% The built-in comparison set
comparison = sb.compare()
kv = comparison.by_label("Kelvin-Voigt substrate")
print(f"reference {comparison.reference!r}: loss factor "
      f"{comparison.by_label(comparison.reference).loss_factor_at_n:.4g} at Omega = Omega_n; "
      f"the Kelvin-Voigt substrate matches it with tau_B = {kv.overrides['tau_B']:.4g} s")
print(f"matched: tau_B={kv.overrides['tau_B']!r}")

# %% Loss factor against frequency and amplitude
fig, (ax_w, ax_a) = plt.subplots(1, 2, figsize=(10.0, 4.2))
for m in comparison.mechanisms:
    style = "--" if m.overrides else "-"
    ax_w.loglog(m.omega_ratio, m.loss_factor_omega, style, label=m.label)
    ax_a.semilogy(m.amplitude, m.loss_factor_amplitude, style, label=m.label)
ax_w.set_xlabel("frequency ratio Ω/Ω_n (–)")
ax_w.set_ylabel("loss factor W_cycle / (2π U_max) (–)")
ax_w.set_title("at the scenes' amplitude")
ax_a.set_xlabel("amplitude A (rad)")
ax_a.set_ylabel("loss factor (–)")
ax_a.set_title("at Ω = Ω_n")
for ax in (ax_w, ax_a):
    ax.grid(True, which="both", alpha=0.3)
ax_w.legend()
fig.tight_layout()
path = out_dir / "damping_comparison.png"
fig.savefig(path, dpi=120)
print(f"wrote {path}")
