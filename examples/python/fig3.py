"""The paper's figure 3 (Trewhela 2024): the small-grain concentration phi
and the velocity u_hat against depth at t_hat = 1, 10, ..., 1e5 for
R_d = 1.25, 2 and 3.33 (graded start), from three `granstokes.run` calls,
with the exact steady state dashed.

    pip install ./python matplotlib
    python examples/python/fig3.py [out.png]
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import granstokes as g

CASES = ["fig3-rd1.25", "fig3-rd2", "fig3-rd3.33"]


def main(out="fig3.png"):
    fig, axes = plt.subplots(2, 3, figsize=(12, 8), sharey=True)
    for col, name in enumerate(CASES):
        r = g.run(name)
        s = g.steady(name)
        for k in range(1, len(r.t_hat)):
            label = f"t_hat = {r.t_hat[k]:.0e}"
            axes[0, col].plot(r.phi[k], r.z_hat, label=label)
            axes[1, col].plot(r.u_hat[k], r.z_hat, label=label)
        axes[0, col].plot(s.phi, s.z_hat, "k--", label="exact steady state")
        axes[1, col].plot(s.u_hat, s.z_hat, "k--", label="exact steady state")
        r_d = r.case["mixture"]["size_ratio"]
        axes[0, col].set_title(f"{name}: R_d = {r_d}")
        axes[0, col].set_xlabel("phi_s")
        axes[1, col].set_xlabel("u_hat = u / u_w")
    for ax in axes[:, 0]:
        ax.set_ylabel("z_hat = z / H (plate at 0)")
    axes[0, 0].invert_yaxis()
    axes[0, 2].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:])
