"""Entity-path layout of a rig recording and its default blueprint.

Entity paths (rerun), shared by :func:`viz.write_recording` and :class:`viz.live.LiveRecording`:

* ``/rig``                         ``ViewCoordinates.RIGHT_HAND_Z_UP`` (static)
* ``/rig/{body}``                  world-frame body pose (``Transform3D``) on ``sim_time``
* ``/rig/{body}/{geom}``           static geometry relative to the body (:mod:`viz.rig_geometry`)
* ``/rig/arrows/{name}``           ``Arrows3D`` (one arrow per pose instant) on ``sim_time``; colour, radius and
                                   label are static
* ``/rig/camera/{camera}``         ``EncodedImage`` (JPEG/PNG) or ``Image`` frames of a MuJoCo camera on ``sim_time``
* ``/signals/{group}/{name}``      ``Scalars`` on ``sim_time`` for a signal with a group (``group`` may hold ``/``,
                                   e.g. ``"aircraft/brake"``), ``/signals/{name}`` for one without;
                                   a static ``SeriesLines`` names the series ``"{name} [{unit}]"``.

The default blueprint (:func:`default_blueprint`) depends only on which signals exist (and on the groups,
which decide their paths): the 3-D view of ``/rig`` (left, with the camera image below it when there is one)
beside tabs of time-series views (right): an *overview* stack (force command against HLA and tire force,
hydraulic pressures, speeds, slip and friction, brake), one tab per signal group and one with all signals.
A view of the overview whose signals are all missing is left out. The time panel is on ``sim_time``.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterable, Mapping, Sequence

import rerun as rr
import rerun.blueprint as rrb

__all__ = [
    "TIMELINE",
    "Views",
    "SIGNALS_ROOT",
    "RIG_ROOT",
    "signal_entity",
    "arrow_entity",
    "camera_entity",
    "series_color",
    "default_blueprint",
]

TIMELINE = "sim_time"
RIG_ROOT = "rig"
SIGNALS_ROOT = "signals"

#: Views, as the caller gives them: ((view name, signal names in the order they are plotted), ...). viz knows no
#: signal names of its own; the rig's views are elisa_twin/sim/signals.py's VIEWS.
Views = Sequence[tuple[str, Sequence[str]]]

# matplotlib's tab10, so two lines in one view never share a colour
_PALETTE = (
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207),
)


def _part(name: str) -> str:
    return rr.escape_entity_path_part(name)


def _group_parts(group: str) -> list[str]:
    parts = [p for p in str(group).strip("/").split("/")]
    if not parts or any(not p for p in parts):
        raise ValueError(f"bad signal group {group!r}: expected a path like 'hla' or 'aircraft/brake'")
    return [_part(p) for p in parts]


def check_groups(groups: Mapping[str, str] | None) -> dict[str, str]:
    """Validate a signal -> group mapping (raises ValueError); returns a plain dict."""
    out: dict[str, str] = {}
    for name, group in dict(groups or {}).items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"groups: signal names must be non-empty strings, got {name!r}")
        if group is None or group == "":
            continue                                  # explicitly ungrouped
        if not isinstance(group, str):
            raise ValueError(f"groups[{name!r}] must be a string, got {group!r}")
        _group_parts(group)
        out[name] = group
    return out


def signal_entity(name: str, groups: Mapping[str, str] | None = None) -> str:
    """Entity path of a signal: ``signals/{group}/{name}`` or ``signals/{name}`` (no leading slash)."""
    group = (groups or {}).get(name)
    parts = [SIGNALS_ROOT, *(_group_parts(group) if group else []), _part(name)]
    return "/".join(parts)


def arrow_entity(name: str) -> str:
    return f"{RIG_ROOT}/arrows/{_part(name)}"


def camera_entity(camera: str) -> str:
    return f"{RIG_ROOT}/camera/{_part(camera)}"


def series_color(name: str, views: Views = ()) -> tuple[int, int, int]:
    """Line colour of a signal: distinct within each of `views`, a stable hash colour otherwise."""
    i = next((names.index(name) for _, names in views if name in names), None)
    if i is None:
        i = zlib.crc32(name.encode()) % len(_PALETTE)
    return _PALETTE[i % len(_PALETTE)]


def _names_and_groups(signals_present, groups) -> tuple[list[str], dict[str, str]]:
    if signals_present is None:
        return [], check_groups(groups)
    if isinstance(signals_present, Mapping) and groups is None:
        groups = signals_present                     # default_blueprint(groups) for "every grouped signal"
    names = [n for n in signals_present]
    return names, check_groups(groups)


def default_blueprint(
    signals_present: Iterable[str] | Mapping[str, str] | None = None,
    groups: Mapping[str, str] | None = None,
    *,
    cameras: Sequence[str] = (),
    timeline: str = TIMELINE,
    views: Views = (),
) -> rrb.Blueprint:
    """The default layout for a rig recording, built from the signals that exist.

    signals_present: names of the recorded signals. A mapping name -> group is accepted too (then it is also
        the groups). ``None`` (the old call ``default_blueprint()``): one time-series view of all ``/signals``.
    groups: signal name -> group path (decides the entity paths the views refer to).
    cameras: MuJoCo cameras whose frames are recorded under ``/rig/camera/{camera}`` (a 2-D view each).
    views: the overview stack ((name, signal names), ...): one time-series view each, of the signals present.
    """
    names, groups = _names_and_groups(signals_present, groups)
    present = set(names)

    rig_view = rrb.Spatial3DView(
        origin=f"/{RIG_ROOT}",
        contents=["+ $origin/**", f"- /{RIG_ROOT}/camera/**"],
        name="rig",
    )
    if cameras:
        cam_views = [rrb.Spatial2DView(origin="/" + camera_entity(c), name=f"camera {c}") for c in cameras]
        left: rrb.Container | rrb.View = rrb.Vertical(rig_view, *cam_views, row_shares=[3] + [2] * len(cam_views))
    else:
        left = rig_view

    overview = []
    for view_name, wanted in views:
        paths = ["/" + signal_entity(n, groups) for n in wanted if n in present]
        if paths:
            overview.append(rrb.TimeSeriesView(origin=f"/{SIGNALS_ROOT}", contents=paths, name=view_name))

    all_view = rrb.TimeSeriesView(origin=f"/{SIGNALS_ROOT}", name="all signals")
    tabs: list[rrb.Container | rrb.View] = []
    if overview:
        tabs.append(rrb.Vertical(*overview, name="overview") if len(overview) > 1 else overview[0])
    used_groups = sorted({groups[n] for n in names if n in groups})
    for g in used_groups:
        origin = "/" + "/".join([SIGNALS_ROOT, *_group_parts(g)])
        tabs.append(rrb.TimeSeriesView(origin=origin, name=g))
    tabs.append(all_view)
    right = rrb.Tabs(*tabs, active_tab=0) if len(tabs) > 1 else tabs[0]

    return rrb.Blueprint(
        rrb.Horizontal(left, right, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=timeline, state="collapsed"),
    )
