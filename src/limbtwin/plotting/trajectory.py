"""Simulated swings of one or several legs, overlaid: the form of the paper's Fig. 10.

Four panels: (a) joint angles, (b) angular accelerations, (c) hip force, (d) knee force
(world x and y components), with the events marked by vertical lines.  Object-oriented
matplotlib only::

    from limbtwin.plotting.trajectory import plot_trajectories
    fig = plot_trajectories([reference, design], labels=["Sys H", "lightest"])
    fig.savefig("trajectory.png")

Each trajectory has its own colour; the two components of a quantity are told apart by
the line style (solid: hip / x, dashed: knee / y).  Later trajectories are drawn thinner,
so that identical curves (equivalent legs) stay visible on top of each other.  Samples
just before and just after each event share its time, so jumps (impacts) are vertical.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from limbtwin.trajectory import Trajectory

EVENT_STYLES = {
    "knee_lock": ":",
    "knee_unlock": (0, (1, 4)),
    "wall_impact": "--",
    "wall_release": (0, (4, 4)),
}


def plot_trajectories(
    trajectories: Sequence[Trajectory] | Trajectory,
    labels: Sequence[str] | None = None,
    *,
    title: str | None = None,
    events: bool = True,
) -> Figure:
    """Overlay the trajectories on four panels; return the Figure (not shown, not saved).

    ``labels`` default to "leg 1", "leg 2", ...  ``events``: draw vertical lines at the
    events of every trajectory (line style by kind, colour by trajectory).
    """
    if isinstance(trajectories, Trajectory):
        trajectories = [trajectories]
    trajectories = list(trajectories)
    if not trajectories:
        raise ValueError("plot_trajectories needs at least one trajectory")
    if labels is None:
        labels = [f"leg {i + 1}" for i in range(len(trajectories))]
    labels = list(labels)
    if len(labels) != len(trajectories):
        raise ValueError(f"{len(labels)} labels for {len(trajectories)} trajectories")

    fig = Figure(figsize=(11, 7.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    (ax_angle, ax_alpha), (ax_hip, ax_knee) = axes
    panels = [
        (ax_angle, "(a) joint angles", "angle (deg)", ("hip $\\theta_1$", "knee $\\theta_2$")),
        (
            ax_alpha,
            "(b) angular accelerations",
            "$\\ddot\\theta$ (rad/s$^2$)",
            ("hip $\\ddot\\theta_1$", "knee $\\ddot\\theta_2$"),
        ),
        (ax_hip, "(c) hip force (support on thigh)", "force (N)", ("$F_x$", "$F_y$")),
        (ax_knee, "(d) knee force (thigh on shank)", "force (N)", ("$F_x$", "$F_y$")),
    ]
    count = len(trajectories)
    for k, trajectory in enumerate(trajectories):
        colour = f"C{k % 10}"
        width = 2.4 - 1.6 * k / max(1, count - 1) if count > 1 else 1.6
        series = [
            np.degrees(trajectory.theta),
            trajectory.alpha,
            trajectory.F_hip,
            trajectory.F_knee,
        ]
        for (ax, *_), values in zip(panels, series, strict=True):
            ax.plot(trajectory.t, values[:, 0], color=colour, lw=width, ls="-")
            ax.plot(trajectory.t, values[:, 1], color=colour, lw=width, ls="--")
        if events:
            for event in trajectory.events:
                for ax, *_ in panels:
                    ax.axvline(
                        event.t,
                        color=colour,
                        lw=0.8,
                        alpha=0.6,
                        ls=EVENT_STYLES.get(event.kind, ":"),
                    )

    for ax, heading, ylabel, components in panels:
        ax.set_title(heading, loc="left", fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.3, alpha=0.5)
        handles = [
            Line2D([], [], color="0.3", ls="-", label=components[0]),
            Line2D([], [], color="0.3", ls="--", label=components[1]),
        ]
        ax.legend(handles=handles, loc="upper right", fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")

    legend = [
        Line2D([], [], color=f"C{k % 10}", lw=2, label=label) for k, label in enumerate(labels)
    ]
    if events and any(t.events for t in trajectories):
        kinds = sorted(
            {e.kind for t in trajectories for e in t.events}, key=list(EVENT_STYLES).index
        )
        legend += [
            Line2D([], [], color="0.4", lw=0.8, ls=EVENT_STYLES[kind], label=kind.replace("_", " "))
            for kind in kinds
        ]
    fig.legend(
        handles=legend,
        loc="outside lower center",
        ncols=min(len(legend), 8),
        fontsize=9,
        frameon=False,
    )
    if title is None:
        first = trajectories[0]
        wall = first.scenario.wall
        where = (
            f"wall at {wall.distance:g} m (restitution {wall.restitution:g}, knee {wall.knee})"
            if wall is not None
            else "no wall"
        )
        title = (
            f"swing from theta1 = {math.degrees(first.scenario.theta1):.4g} deg, "
            f"theta2 = {math.degrees(first.scenario.theta2):.4g} deg; {where}"
        )
    fig.suptitle(title, fontsize=11)
    return fig
