"""Least-squares plane fits z = a + b*N + c*T with R^2 (the paper's eqs. 16-19) and their PNGs."""

import numpy as np

__all__ = ["fit_plane", "plot_plane", "MIN_POINTS"]

#: Fewest points for a fit with a meaningful R² (three parameters).
MIN_POINTS = 4


def fit_plane(n, t, z):
    """Fit ``z = a + b*n + c*t`` by least squares.

    Returns
    -------
    dict or None
        ``a``, ``b``, ``c``, ``r2`` and ``points``; None when the points do not over-determine
        a plane (fewer than :data:`MIN_POINTS`: three points always fit exactly, R² = 1 says
        nothing) or all lie on one line of the (N, T) plane.
    """
    n, t, z = (np.asarray(v, dtype=float) for v in (n, t, z))
    if not (n.shape == t.shape == z.shape) or n.ndim != 1:
        raise ValueError("n, t and z must be 1-D sequences of the same length")
    if len(z) < MIN_POINTS:
        return None
    a = np.column_stack([np.ones_like(n), n, t])
    if np.linalg.matrix_rank(a) < 3:
        return None
    coef, *_ = np.linalg.lstsq(a, z, rcond=None)
    resid = z - a @ coef
    ss_tot = float(np.sum((z - z.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else 1.0
    return {"a": float(coef[0]), "b": float(coef[1]), "c": float(coef[2]), "r2": r2,
            "points": int(len(z))}


def plot_plane(path, n, t, z, fit, *, title, zlabel):
    """Write a PNG with the measured points and the fitted plane (deterministic metadata)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6, 4.5), dpi=100)
    ax = fig.add_subplot(projection="3d")
    ax.scatter(n, t, z, color="tab:red", label="measured")
    if fit is not None:
        gn, gt = np.meshgrid(np.linspace(min(n), max(n), 10), np.linspace(min(t), max(t), 10))
        ax.plot_surface(gn, gt, fit["a"] + fit["b"] * gn + fit["c"] * gt, alpha=0.35,
                        color="tab:blue")
        title += f"\n{fit['a']:.4g} + {fit['b']:.4g} N + {fit['c']:.4g} T,  R² = {fit['r2']:.4f}"
    ax.set_xlabel("N")
    ax.set_ylabel("T")
    ax.set_zlabel(zlabel)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
