"""The ``design.png`` figure: reference and best design drawn to scale, and the
verification trajectories of both overlaid (angles, hip and knee forces)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from limbtwin.objectives import get_objective
from limbtwin.plotting.legs import plot_legs

REFERENCE_STYLE = {"color": "0.2", "lw": 2.2, "alpha": 0.55}
DESIGN_STYLE = {"color": "#d62728", "lw": 1.1, "ls": "--"}


def _event_lines(ax, trajectory) -> None:
    for event in getattr(trajectory, "events", ()):
        ax.axvline(event.t, color="0.8", lw=0.6, zorder=0)


def plot_design(problem, best, verification=None) -> Figure:
    """Reference vs ``best`` (a :class:`~limbtwin.design.DesignResult` or a Leg) as legs,
    plus, when ``verification`` carries trajectories, theta1, theta2, |F_hip| and |F_knee|
    of both over time (the design dashed on top of the reference: identical curves
    overlap)."""
    leg = getattr(best, "leg", best)
    objective = get_objective(problem.objective)
    has_traces = verification is not None and verification.reference_trajectory is not None
    fig = Figure(figsize=(12.5 if has_traces else 6.0, 6.2), layout="constrained")
    if has_traces:
        grid = fig.add_gridspec(4, 2, width_ratios=(1.0, 1.35))
        legs_ax = fig.add_subplot(grid[:, 0])
    else:
        legs_ax = fig.add_subplot()
    change = ""
    ref_value = objective.value(problem.reference)
    value = objective.value(leg)
    if ref_value:
        change = f" ({(value - ref_value) / abs(ref_value):+.1%})"
    plot_legs(
        {"reference": problem.reference, "best design": leg},
        ax=legs_ax,
        title=f"{objective.name}: {ref_value:.4g} -> {value:.4g}{change}",
    )
    fig.suptitle(problem.name, fontsize=11)
    if not has_traces:
        return fig

    ref, des = verification.reference_trajectory, verification.design_trajectory
    panels = (
        ("theta1 (deg)", lambda tr: np.degrees(tr.theta[:, 0])),
        ("theta2, knee flexion (deg)", lambda tr: np.degrees(tr.theta[:, 1])),
        ("|F_hip| (N)", lambda tr: np.linalg.norm(tr.F_hip, axis=1)),
        ("|F_knee| (N)", lambda tr: np.linalg.norm(tr.F_knee, axis=1)),
    )
    axes = []
    for row, (ylabel, series) in enumerate(panels):
        ax = fig.add_subplot(grid[row, 1], sharex=axes[0] if axes else None)
        _event_lines(ax, ref)
        ax.plot(ref.t, series(ref), label="reference", **REFERENCE_STYLE)
        ax.plot(des.t, series(des), label="best design", **DESIGN_STYLE)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.tick_params(labelsize=8)
        if row < len(panels) - 1:
            ax.tick_params(labelbottom=False)
        axes.append(ax)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    status = {True: "passed", False: "FAILED", None: "reported"}[verification.passed]
    axes[0].set_title(
        f"verification ({verification.level}, {status}): max|dtheta| "
        f"{verification.max_abs_dtheta:.1e} rad, max|dF_hip| {verification.max_abs_dF_hip:.1e} N, "
        f"max|dF_knee| {verification.max_abs_dF_knee:.1e} N",
        fontsize=8,
    )
    return fig
