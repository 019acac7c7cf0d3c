"""Plots of gaits and runs (needs the ``plot`` extra: ``pip install 'cpgwalk[plot]'``).

- :func:`stick_figure`: the leg (or both legs of a two-leg robot, their hips on the carriage)
  drawn at regular intervals over a run (the paper's Figs. 7, 8 and 10);
- :func:`animate`: the legs walking, saved as GIF (Pillow) or MP4 (ffmpeg);
- :func:`gait_diagram`: each leg's stance phases as bars over time (Hildebrand's gait
  diagram), with :func:`stance_intervals` the bars' times;
- :func:`displacement`: body displacement against time, one or several gaits (Figs. 9, 11);
- :func:`cpg_outputs`: the neurons' ``V`` (the commanded angles) and ``q`` of a leg;
- :func:`joint_angles`: a leg's actual and commanded joint angles, stance shaded;
- :func:`convergence`: the optimiser's best and mean cost per generation;
- :func:`dynamics`: a dynamic-model run: the stick figure with the foot's contact force,
  the carriage speed, and the foot's slip in stance;
- :func:`pareto`: an NSGA-II front of J1 against energy with the ``J2 = const`` lines of
  chosen energy weights.

Each function takes a :class:`~cpgwalk.Trace` (or a mapping of its columns, e.g. the topics
of :func:`~cpgwalk.read_mcap` merged into one dict, with ``settings``) and returns the
matplotlib ``Figure`` it drew on. Figures are made without pyplot, so nothing is shown and no
global state is touched; call ``fig.savefig(...)``.

A two-leg robot's trace (``trace.has_two_legs``) has the first leg's columns unprefixed and
the second leg's prefixed ``leg2.``; the functions that draw one leg take ``leg=1`` or
``leg=2``, and the robot (where the hips sit on the carriage, the legs' names) comes from
``settings.robot`` (a :class:`~cpgwalk.Trace`'s own settings by default).
"""

from __future__ import annotations

import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib import animation
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from ._cpgwalk import InvalidParameterError, Settings, Trace

__all__ = [
    "LegPoints",
    "animate",
    "convergence",
    "cpg_outputs",
    "displacement",
    "dynamics",
    "gait_diagram",
    "joint_angles",
    "leg_points",
    "pareto",
    "stance_intervals",
    "stick_figure",
]

_Floats = npt.NDArray[np.float64]
TraceLike = Trace | Mapping[str, npt.ArrayLike]


def _column(trace: TraceLike, name: str) -> _Floats:
    try:
        values = trace[name]
    except KeyError:
        raise InvalidParameterError(f"the trace has no column {name!r}") from None
    return np.asarray(values, dtype=np.float64)


def _settings(trace: TraceLike, settings: Settings | None) -> Settings:
    if settings is not None:
        return settings
    if isinstance(trace, Trace):
        return trace.settings
    return Settings()


def _has_second_leg(trace: TraceLike) -> bool:
    if isinstance(trace, Trace):
        return trace.has_two_legs
    return "leg2.theta2" in trace


def _legs(trace: TraceLike, s: Settings) -> list[int]:
    """The legs to draw, ``[1]`` or ``[1, 2]``: the settings' robot's."""
    n = len(s.robot.legs)
    if n == 1 and _has_second_leg(trace):
        raise InvalidParameterError(
            "the trace has a second leg's columns (leg2.*) but the settings' robot has one "
            "leg: pass settings=Settings(robot=...) with the two-leg robot that made it"
        )
    return list(range(1, n + 1))


def _prefix(leg: int) -> str:
    """The column prefix of leg ``leg`` (1 or 2)."""
    if leg == 1:
        return ""
    if leg == 2:
        return "leg2."
    raise InvalidParameterError(
        f"leg = {leg!r} is invalid: give 1 (the first or only leg) or 2 (a two-leg robot's second)"
    )


def _check_leg(leg: int, s: Settings) -> None:
    n = len(s.robot.legs)
    if leg not in range(1, n + 1):
        raise InvalidParameterError(
            f"leg = {leg!r} is invalid: the robot {s.robot.name!r} has legs 1 to {n}"
        )


def _leg_name(leg: int, s: Settings) -> str:
    return s.robot.legs[leg - 1][0]


@dataclass(frozen=True)
class LegPoints:
    """The leg's joints at every sample: ``(n, 2)`` arrays of ``(x, y)`` (m)."""

    hip: _Floats
    knee: _Floats
    foot: _Floats


def leg_points(trace: TraceLike, settings: Settings | None = None, leg: int = 1) -> LegPoints:
    """Hip, knee and foot of leg ``leg`` (1, or 2 for a two-leg robot's second leg, from its
    ``leg2.`` columns) from its actual angles: its hip on the carriage at
    ``(x_b + hip_x, h)`` (``hip_x`` from ``settings.robot.legs``; 0 for the one leg),
    ``knee = hip + L1 (sin θ2, −cos θ2)``, ``foot = knee + L2 (sin(θ2−θ3), −cos(θ2−θ3))``."""
    s = _settings(trace, settings)
    _check_leg(leg, s)
    hip_x = s.robot.legs[leg - 1][1]
    p = _prefix(leg)
    x_b = _column(trace, "x_b")
    th2, th3 = _column(trace, p + "theta2"), _column(trace, p + "theta3")
    hip = np.column_stack([x_b + hip_x, np.full_like(x_b, s.hip_height)])
    knee = hip + s.l1 * np.column_stack([np.sin(th2), -np.cos(th2)])
    foot = knee + s.l2 * np.column_stack([np.sin(th2 - th3), -np.cos(th2 - th3)])
    return LegPoints(hip=hip, knee=knee, foot=foot)


def _frames(t: _Floats, every: float, start: float, end: float | None) -> npt.NDArray[np.intp]:
    """Sample indices at ``start, start + every, ...`` up to ``end``."""
    if not every > 0:
        raise InvalidParameterError(f"every = {every} is invalid: expected a positive interval (s)")
    stop = float(t[-1]) if end is None else end
    times = np.arange(start, stop + every * 1e-9, every)
    idx = np.searchsorted(t, times - 1e-12)
    return np.unique(idx[idx < len(t)])


def _ground(ax: Axes, x_min: float, x_max: float, s: Settings) -> None:
    pad = 0.2 * (s.l1 + s.l2)
    ax.axhline(0.0, color="0.3", lw=1.5)
    ax.fill_between([x_min - pad, x_max + pad], -0.02, 0.0, color="0.85", zorder=0)
    ax.axhline(s.hip_height, color="0.6", lw=0.8, ls="--")
    ax.set_xlim(x_min - pad, x_max + pad)
    ax.set_ylim(-0.02, s.hip_height + 0.03)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


#: Each leg's colour map (darker as time goes on) and its feet's stance marker colour.
_LEG_STYLE = {1: ("Blues", "tab:red"), 2: ("Oranges", "tab:purple")}


def stick_figure(
    trace: TraceLike,
    every: float = 0.1,
    start: float = 0.0,
    end: float | None = None,
    settings: Settings | None = None,
    ax: Axes | None = None,
) -> Figure:
    """The leg as a stick figure every ``every`` seconds from ``start`` to ``end`` (default:
    the whole run), darker as time goes on, feet in stance marked; the rail and the ground.
    A two-leg robot's legs are both drawn (the first in blues, the second in oranges), their
    hips joined by the carriage."""
    s = _settings(trace, settings)
    legs = _legs(trace, s)
    t = _column(trace, "t")
    idx = _frames(t, every, start, end)
    fig, ax = _figure(ax, (9.0, 3.2))
    points = {leg: leg_points(trace, s, leg) for leg in legs}
    if len(legs) > 1:
        carriage = [np.array([points[1].hip[i], points[2].hip[i]]) for i in idx]
        ax.add_collection(LineCollection(carriage, colors="0.45", linewidths=2.2, zorder=2))
    any_stance = False
    for leg, pts in points.items():
        cmap, marker_colour = _LEG_STYLE[leg]
        colours = _cmap(len(idx), cmap)
        segments = [np.array([pts.hip[i], pts.knee[i], pts.foot[i]]) for i in idx]
        ax.add_collection(LineCollection(segments, colors=colours, linewidths=1.4))
        ax.scatter(pts.hip[idx, 0], pts.hip[idx, 1], s=10, c=colours, zorder=3)
        stance = _column(trace, _prefix(leg) + "stance")[idx] > 0.5
        any_stance = any_stance or bool(stance.any())
        name = "foot" if len(legs) == 1 else f"{_leg_name(leg, s)} foot"
        ax.scatter(
            pts.foot[idx][stance, 0],
            pts.foot[idx][stance, 1],
            s=14,
            marker="^",
            color=marker_colour,
            zorder=3,
            label=f"{name} in stance",
        )
    xs = np.concatenate(
        [np.concatenate([p.hip[idx, 0], p.foot[idx, 0], p.knee[idx, 0]]) for p in points.values()]
    )
    _ground(ax, float(xs.min()), float(xs.max()), s)
    what = "leg" if len(legs) == 1 else "legs"
    ax.set_title(f"{what} every {every:g} s, t = {t[idx[0]]:g} to {t[idx[-1]]:g} s")
    if any_stance:
        ax.legend(loc="upper right", fontsize="small")
    return fig


def stance_intervals(
    trace: TraceLike, leg: int = 1, start: float = 0.0, end: float | None = None
) -> list[tuple[float, float]]:
    """Leg ``leg``'s stance phases from ``start`` to ``end`` (default: the whole run) as
    ``(begin, duration)`` pairs (s), the bars of :func:`gait_diagram`. Each sample ``k``
    stands for ``[t_k, t_k + dt)``, so the durations add up to the duty factor times the
    time shown. For a mapping of columns, ``leg=2`` reads its ``leg2.stance``."""
    t = _column(trace, "t")
    stance = _column(trace, _prefix(leg) + "stance") > 0.5
    keep = (t >= start) & (t <= (t[-1] if end is None else end))
    t, stance = t[keep], stance[keep]
    if len(t) == 0:
        return []
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    edges = np.diff(np.concatenate([[0], stance.astype(np.int8), [0]]))
    begins = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return [(float(t[b]), float(t[e] - t[b]) + dt) for b, e in zip(begins, ends, strict=True)]


def gait_diagram(
    trace: TraceLike,
    start: float = 0.0,
    end: float | None = None,
    settings: Settings | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Hildebrand's gait diagram: each leg's stance phases as horizontal bars against time
    from ``start`` to ``end`` (default: the whole run), one row per leg named as the robot
    names it (the first leg on top), with each leg's duty factor over that time; for two
    legs, the times both feet are down (double support) shaded."""
    s = _settings(trace, settings)
    legs = _legs(trace, s)
    t = _column(trace, "t")
    stop = float(t[-1]) if end is None else end
    fig, ax = _figure(ax, (8.0, 1.0 + 0.7 * len(legs)))
    keep = (t >= start) & (t <= stop)
    labels = []
    for row, leg in enumerate(legs):
        y = len(legs) - 1 - row
        bars = stance_intervals(trace, leg, start, end)
        ax.broken_barh(bars, (y - 0.35, 0.7), facecolors=_LEG_STYLE[leg][1], alpha=0.85)
        in_stance = _column(trace, _prefix(leg) + "stance")[keep] > 0.5
        duty = float(in_stance.mean()) if len(in_stance) else 0.0
        name = "leg" if len(legs) == 1 else _leg_name(leg, s)
        labels.append((y, f"{name}\n(duty {duty:.2f})"))
    if len(legs) > 1:
        both = (_column(trace, "stance") > 0.5) & (_column(trace, "leg2.stance") > 0.5)
        ax.fill_between(
            t[keep],
            0,
            1,
            where=both[keep],
            transform=ax.get_xaxis_transform(),
            color="0.5",
            alpha=0.15,
            step="post",
            label="double support",
        )
        ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), fontsize="small", frameon=False)
    ax.set_yticks([y for y, _ in labels], [label for _, label in labels])
    ax.set_ylim(-0.6, len(legs) - 0.4)
    ax.set_xlim(start, stop)
    ax.set_xlabel("t (s)")
    ax.set_title("gait diagram: stance phases")
    ax.grid(axis="x", alpha=0.3)
    return fig


def animate(
    trace: TraceLike,
    path: str | Path,
    fps: int = 25,
    speed: float = 1.0,
    settings: Settings | None = None,
    dpi: int = 80,
) -> Figure:
    """The leg (both legs of a two-leg robot, on their carriage) walking, saved to ``path``:
    ``.gif`` with Pillow, ``.mp4`` with ffmpeg (which must be installed). ``speed`` > 1 plays
    faster than real time. Returns the Figure."""
    path = Path(path)
    suffix = path.suffix.lower()
    writer: animation.AbstractMovieWriter
    if suffix == ".gif":
        writer = animation.PillowWriter(fps=fps)
    elif suffix == ".mp4":
        if shutil.which("ffmpeg") is None:
            raise InvalidParameterError(f"{path}: writing MP4 needs ffmpeg on PATH; use .gif")
        writer = animation.FFMpegWriter(fps=fps)
    else:
        raise InvalidParameterError(
            f"{path}: the animation format is chosen by suffix, .gif or .mp4"
        )
    s = _settings(trace, settings)
    t = _column(trace, "t")
    points = [leg_points(trace, s, leg) for leg in _legs(trace, s)]
    idx = _frames(t, speed / fps, float(t[0]), None)
    fig, ax = _figure(None, (7.0, 2.8))
    xs = np.concatenate([np.concatenate([p.hip[:, 0], p.foot[:, 0]]) for p in points])
    _ground(ax, float(xs.min()), float(xs.max()), s)
    (carriage,) = ax.plot([], [], "-", color="0.45", lw=3.0)
    lines = [
        ax.plot([], [], "-o", color=colour, lw=2.5, ms=4)[0]
        for colour, _ in zip(("tab:blue", "tab:orange"), points, strict=False)
    ]
    trails = [
        ax.plot([], [], color=colour, lw=0.8, alpha=0.6)[0]
        for colour, _ in zip(("tab:red", "tab:purple"), points, strict=False)
    ]
    label = ax.text(0.01, 0.95, "", transform=ax.transAxes, va="top")

    def draw(frame: int) -> tuple[Any, ...]:
        i = idx[frame]
        for line, trail, pts in zip(lines, trails, points, strict=True):
            line.set_data(
                [pts.hip[i, 0], pts.knee[i, 0], pts.foot[i, 0]],
                [pts.hip[i, 1], pts.knee[i, 1], pts.foot[i, 1]],
            )
            trail.set_data(pts.foot[: i + 1, 0], pts.foot[: i + 1, 1])
        if len(points) > 1:
            carriage.set_data(
                [points[0].hip[i, 0], points[1].hip[i, 0]],
                [points[0].hip[i, 1], points[1].hip[i, 1]],
            )
        label.set_text(f"t = {t[i]:.2f} s")
        return (*lines, *trails, carriage, label)

    anim = animation.FuncAnimation(fig, draw, frames=len(idx), interval=1000 / fps, blit=False)
    anim.save(str(path), writer=writer, dpi=dpi)
    return fig


def displacement(
    traces: TraceLike | Sequence[TraceLike],
    labels: Sequence[str] | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Body displacement ``x_b(t) − x_b(0)`` against time, for one gait or several (e.g. the
    J1 and J2 gaits side by side)."""
    many = list(traces) if isinstance(traces, Sequence) else [traces]
    names = list(labels) if labels is not None else [f"gait {i + 1}" for i in range(len(many))]
    fig, ax = _figure(ax, (7.0, 3.5))
    for trace, name in zip(many, names, strict=False):
        t, x = _column(trace, "t"), _column(trace, "x_b")
        ax.plot(t, x - x[0], label=name, lw=1.2)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("body displacement (m)")
    ax.grid(alpha=0.3)
    if len(many) > 1 or labels is not None:
        ax.legend()
    return fig


def cpg_outputs(trace: TraceLike, end: float | None = None, leg: int = 1) -> Figure:
    """Leg ``leg``'s hip and knee neurons over time (``leg=2``: a two-leg robot's second
    leg's, its ``leg2.`` columns): ``V`` (the commanded angle) and ``q``."""
    fig = Figure(figsize=(8.0, 4.5), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    t = _column(trace, "t")
    keep = t <= (t[-1] if end is None else end)
    p = _prefix(leg)
    for ax, joint, v, q in zip(axes, ("hip", "knee"), ("V2", "V3"), ("q2", "q3"), strict=True):
        ax.plot(t[keep], _column(trace, p + v)[keep], label=f"{p}{v} (commanded angle)", lw=1.2)
        ax.plot(t[keep], _column(trace, p + q)[keep], label=p + q, lw=1.0, alpha=0.8)
        ax.set_ylabel(f"{joint} CPG")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("t (s)")
    return fig


def joint_angles(trace: TraceLike, end: float | None = None, leg: int = 1) -> Figure:
    """Leg ``leg``'s actual and commanded ``θ2`` and ``θ3`` over time, its stance phases
    shaded (``leg=2``: a two-leg robot's second leg's, its ``leg2.`` columns)."""
    fig = Figure(figsize=(8.0, 4.5), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    t = _column(trace, "t")
    keep = t <= (t[-1] if end is None else end)
    p = _prefix(leg)
    stance = _column(trace, p + "stance")[keep] > 0.5
    for ax, name in zip(axes, (p + "theta2", p + "theta3"), strict=True):
        ax.plot(t[keep], _column(trace, name)[keep], label=f"{name} (actual)", lw=1.3)
        ax.plot(t[keep], _column(trace, name + "_cmd")[keep], "--", label="commanded", lw=1.0)
        lo, hi = ax.get_ylim()
        ax.fill_between(
            t[keep], lo, hi, where=stance, color="tab:green", alpha=0.12, label="stance", step="mid"
        )
        ax.set_ylim(lo, hi)
        ax.set_ylabel(f"{name} (rad)")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("t (s)")
    return fig


def dynamics(
    trace: TraceLike,
    every: float = 0.05,
    start: float = 0.0,
    end: float | None = 2.0,
    settings: Settings | None = None,
) -> Figure:
    """A run of the dynamic model (a trace with ``f_normal``, ``f_tangential`` and ``dx_b``):

    - top: the leg every ``every`` s from ``start`` to ``end`` with the ground's force on the
      foot as an arrow (normal plus friction; 1 cm per 5 N);
    - middle: the carriage speed ``ẋ_b``, stance shaded (its coasting after lift-off is what
      the kinematic model forbids);
    - bottom: the normal force and the foot's slip speed in stance (the contact point's
      speed along the ground, from the foot centre's speed and the shank's rotation).
    """
    s = _settings(trace, settings)
    t = _column(trace, "t")
    for name in ("f_normal", "f_tangential", "dx_b", "dtheta2", "dtheta3"):
        _column(trace, name)
    fig = Figure(figsize=(9.0, 8.0), layout="constrained")
    top, mid, low = fig.subplots(3, 1, height_ratios=[1.3, 1.0, 1.0])
    stick_figure(trace, every=every, start=start, end=end, settings=s, ax=top)
    pts = leg_points(trace, s)
    idx = _frames(t, every, start, end)
    normal, tangential = _column(trace, "f_normal"), _column(trace, "f_tangential")
    scale = 0.01 / 5.0
    touching = idx[normal[idx] > 0.0]
    top.quiver(
        pts.foot[touching, 0],
        pts.foot[touching, 1],
        tangential[touching] * scale,
        normal[touching] * scale,
        angles="xy",
        scale_units="xy",
        scale=1.0,
        color="tab:orange",
        width=0.003,
        label="ground force (1 cm : 5 N)",
    )
    top.legend(loc="upper right", fontsize="small")
    keep = (t >= start) & (t <= (t[-1] if end is None else end))
    stance = _column(trace, "stance") > 0.5
    mid.plot(t[keep], _column(trace, "dx_b")[keep], lw=1.1, color="tab:blue")
    mid.fill_between(
        t[keep],
        0,
        1,
        where=stance[keep],
        transform=mid.get_xaxis_transform(),
        color="tab:red",
        alpha=0.12,
        label="stance",
    )
    mid.set_ylabel("carriage speed (m/s)")
    mid.grid(alpha=0.3)
    mid.legend(loc="upper right", fontsize="small")
    th2, th3 = _column(trace, "theta2"), _column(trace, "theta3")
    w2, w3 = _column(trace, "dtheta2"), _column(trace, "dtheta3")
    # The contact point (below the foot centre by the radius) moves along x at
    # ẋ_b + L1 cos θ2 θ̇2 + (L2 cos(θ2−θ3) + r)(θ̇2 − θ̇3); r from the bench file if known.
    radius = 0.01
    if s.bench_toml:
        import tomllib

        radius = float(tomllib.loads(s.bench_toml).get("links", {}).get("foot_radius", radius))
    slip = (
        _column(trace, "dx_b")
        + s.l1 * np.cos(th2) * w2
        + (s.l2 * np.cos(th2 - th3) + radius) * (w2 - w3)
    )
    low.plot(t[keep], normal[keep], lw=1.0, color="tab:orange", label="normal force (N)")
    low.set_ylabel("normal force (N)")
    low.grid(alpha=0.3)
    twin = low.twinx()
    twin.plot(
        t[keep & stance],
        slip[keep & stance],
        ".",
        ms=1.5,
        color="tab:purple",
        label="slip in stance (m/s)",
    )
    twin.set_ylabel("slip speed in stance (m/s)")
    low.set_xlabel("t (s)")
    low.legend(loc="upper left", fontsize="small")
    twin.legend(loc="upper right", fontsize="small")
    return fig


def convergence(history: Mapping[str, npt.ArrayLike] | Any, ax: Axes | None = None) -> Figure:
    """The optimiser's convergence: best and mean cost per generation, and the feasible
    fraction. ``history`` is ``Result.history``, ``Optimizer.history()`` or a ``Result``."""
    h = getattr(history, "history", history)
    gen = np.asarray(h["generation"], dtype=np.float64)
    fig, ax = _figure(ax, (7.0, 3.8))
    ax.plot(gen, np.asarray(h["best_cost"], dtype=np.float64), label="best", lw=1.6)
    ax.plot(gen, np.asarray(h["mean_cost"], dtype=np.float64), label="mean", lw=1.0, alpha=0.8)
    ax.set_xlabel("generation")
    ax.set_ylabel("cost")
    ax.grid(alpha=0.3)
    share = ax.twinx()
    share.plot(
        gen,
        np.asarray(h["feasible_fraction"], dtype=np.float64),
        color="tab:green",
        lw=0.8,
        ls=":",
        label="feasible fraction",
    )
    share.set_ylim(0.0, 1.05)
    share.set_ylabel("feasible fraction")
    lines = ax.get_legend_handles_labels()
    more = share.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], loc="upper right", fontsize="small")
    return fig


def pareto(
    front: Any,
    weights: Sequence[float] = (1.0,),
    ax: Axes | None = None,
    distance: bool = True,
) -> Figure:
    """An NSGA-II front: energy against J1 for each gait (coloured by distance when known),
    and for each energy weight ``w_E`` in ``weights`` the line ``J2 = J1 + w_E * energy =
    const`` through the front's lowest-J2 gait, which is marked. ``front`` is a
    :class:`cpgwalk.Front` (``read_pareto``, ``Result.front``), a ``Result``, or a mapping
    with ``j1`` and ``energy`` arrays (``Optimizer.front``)."""
    f = getattr(front, "front", front)
    if f is None:
        raise InvalidParameterError("no front: the run was not NSGA-II")

    def get(key: str) -> Any:
        return f[key] if isinstance(f, Mapping) else getattr(f, key)

    j1 = np.asarray(get("j1"), dtype=np.float64)
    energy = np.asarray(get("energy"), dtype=np.float64)
    dist = None
    if distance:
        try:
            dist = np.asarray(get("distance"), dtype=np.float64)
        except (KeyError, AttributeError):
            dist = None
    fig, ax = _figure(ax, (6.4, 4.6))
    if dist is not None and len(dist) and np.isfinite(dist).all():
        points = ax.scatter(j1, energy, c=dist, s=14, cmap="viridis", zorder=3)
        fig.colorbar(points, ax=ax, label="distance (m)")
    else:
        ax.scatter(j1, energy, s=14, color="tab:blue", zorder=3, label="front")
    ax.set_xlabel("J1 = -sum x_b")
    ax.set_ylabel("energy = sum(theta2^2 + theta3^2)")
    ax.grid(alpha=0.3)
    if len(j1):
        span = np.array([j1.min(), j1.max()], dtype=np.float64)
        pad = 0.05 * max(span[1] - span[0], 1.0)
        xs = np.array([span[0] - pad, span[1] + pad])
        top = float(energy.max()) * 1.1 + 1.0
        for k, w in enumerate(weights):
            if not np.isfinite(w) or w <= 0:
                raise InvalidParameterError(f"weights[{k}] = {w}: an energy weight must be > 0")
            j2 = j1 + w * energy
            i = int(np.nanargmin(j2))
            colour = f"C{(k + 1) % 10}"
            ax.plot(
                xs,
                (j2[i] - xs) / w,
                color=colour,
                lw=1.0,
                ls="--",
                label=f"J2 = {j2[i]:.4g} at w_E = {w:g}",
            )
            ax.plot([j1[i]], [energy[i]], marker="o", ms=9, mfc="none", color=colour, zorder=4)
        ax.set_xlim(xs[0], xs[1])
        ax.set_ylim(0.0, top)
        ax.legend(loc="upper right", fontsize="small")
    else:
        ax.text(
            0.5,
            0.5,
            "no feasible gait on the front",
            transform=ax.transAxes,
            ha="center",
            va="center",
        )
    return fig


def _figure(ax: Axes | None, size: tuple[float, float]) -> tuple[Figure, Axes]:
    if ax is not None:
        fig = ax.get_figure()
        if not isinstance(fig, Figure):
            raise InvalidParameterError("the axes given belong to no figure")
        return fig, ax
    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.add_subplot()


def _cmap(n: int, name: str = "Blues") -> npt.NDArray[np.float64]:
    """The colour map ``name`` from light to dark, ``n`` RGBA colours."""
    from matplotlib import colormaps

    return np.asarray(colormaps[name](np.linspace(0.35, 1.0, max(n, 1))), dtype=np.float64)


def archive(
    archive: Any,
    x: str | None = None,
    y: str | None = None,
    value: str = "distance",
    ax: Axes | None = None,
) -> Figure:
    """A repertoire's map as a heatmap: each elite's cell over descriptors ``x`` and ``y``
    (default the archive's first two; one descriptor gives a single row) coloured by its
    ``value`` column (``"distance"``, ``"j1"`` or any other), empty cells blank.
    ``archive`` is a :class:`cpgwalk.Archive` (``read_archive``). With the run's grid known
    (``config.toml`` beside the archive) the heatmap's cells are the archive's, else 20 bins
    over the elites' span."""
    names = list(archive.descriptors)
    if not names:
        raise InvalidParameterError("the archive has no descriptors")
    x = x if x is not None else names[0]
    y = y if y is not None else (names[1] if len(names) > 1 else None)
    for name in (x, y, value):
        if name is not None and name not in archive.columns:
            raise InvalidParameterError(f"{name!r} is not a column of the archive: {names}")

    def axis(name: str) -> tuple[_Floats, npt.NDArray[np.intp]]:
        values = np.asarray(archive[name], dtype=np.float64)
        if archive.ranges is not None and name in names:
            (lo, hi), n = archive.ranges[names.index(name)], archive.cells[names.index(name)]
        else:
            lo = float(values.min()) if len(values) else 0.0
            hi = float(values.max()) if len(values) else 1.0
            hi, n = (hi if hi > lo else lo + 1.0), 20
        edges = np.linspace(lo, hi, n + 1)
        index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, n - 1)
        return edges, index

    x_edges, xi = axis(x)
    if y is not None:
        y_edges, yi = axis(y)
    else:
        y_edges, yi = np.array([0.0, 1.0]), np.zeros(len(archive), dtype=np.intp)
    grid = np.full((len(y_edges) - 1, len(x_edges) - 1), np.nan)
    colour = np.asarray(archive[value], dtype=np.float64)
    for i, j, v in zip(yi.tolist(), xi.tolist(), colour.tolist(), strict=True):
        if np.isnan(grid[i, j]) or v > grid[i, j]:
            grid[i, j] = v
    fig, ax = _figure(ax, (6.4, 4.8))
    mesh = ax.pcolormesh(x_edges, y_edges, np.ma.masked_invalid(grid), cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=value)
    ax.set_xlabel(x)
    ax.set_ylabel(y if y is not None else "")
    if y is None:
        ax.set_yticks([])
    ax.set_title(f"{len(archive)} elites")
    return fig
