"""`rolecast view`: the cell in 3D, served on localhost by viser.

viser rather than meshcat: its web client is one file shipped inside the wheel (and its
environment maps in the package too), served from the same port as its websocket, so the page
needs no network and no second process; meshcat needs a ZeroMQ server process beside the
viewer. viser also has the GUI the plan needs (a task selector, a step selector, a markdown
panel for the cost terms) and a scene API that sets a node's pose without resending its mesh,
which is what moving an agent to another configuration is.

The scene's names are stable, because tests and tools read them: `/agents/AGENT/links/LINK`
(a link's mesh, posed by forward kinematics), `/agents/AGENT/base`, `/poses/POSE` (a frame),
`/reach/POSE/AGENT/TCP` (the sphere's N points, green reached, red not), `/loads/AGENT` (the
load at the TCP) and `/terms/AGENT` (the task's cost terms beside the agent).
"""

from __future__ import annotations

import contextlib
import io
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from compiler.pictures.cell import Cell, Moment, moments, posture, short_terms, terms_line
from compiler.pictures.figures import tasks_in_order

if TYPE_CHECKING:
    import viser

REST = "(every agent at rest)"
REACHED = (40, 170, 60)
MISSED = (210, 40, 40)
SHAPES = ("circle", "square", "diamond", "rounded", "sparkle")
BODY_COLOURS = ((200, 200, 205), (70, 130, 200), (120, 180, 90), (200, 150, 60),
                (160, 100, 180))
LOAD_COLOUR = (240, 180, 40)
LOAD_DENSITY = 2700.0
"""kg/m^3: a load is drawn as a cube of aluminium of its mass (the paper's profiles)."""


def _wxyz(matrix: np.ndarray) -> np.ndarray:
    """A rotation matrix as the unit quaternion (w, x, y, z) viser takes."""
    m = matrix[:3, :3]
    trace = float(np.trace(m))
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    out = np.asarray(q)
    return out / np.linalg.norm(out)


class Scene:
    """The cell in a viser server, and the task selector that moves its agents."""

    def __init__(self, server: viser.ViserServer, cell: Cell) -> None:
        self.server = server
        self.cell = cell
        self.plan = cell.plan
        self.links: dict[str, dict[str, Any]] = {}
        self.loads: dict[str, Any] = {}
        self.terms: dict[str, Any] = {}
        self.clouds: list[Any] = []
        self.tasks = [t.name for t in tasks_in_order(self.plan)]
        self._moments: list[Moment] = []
        self.current: dict[str, dict[str, float]] = {}
        """agent -> the joint values it is drawn at (empty: at rest)"""
        self._build()

    # -- building -----------------------------------------------------------------------------

    def _build(self) -> None:
        scene = self.server.scene
        scene.set_up_direction("+z")
        floor = min((b.base[2, 3] for b in self.cell.bodies.values()), default=0.0)
        humans = [b for b in self.cell.bodies.values() if b.kind == "human"]
        floor = min(b.base[2, 3] for b in humans) if humans else floor
        centre = self._centre()
        scene.add_grid("/floor", width=3.0, height=3.0, cell_size=0.25,
                       position=(float(centre[0]), float(centre[1]), float(floor)))
        scene.add_frame("/world", axes_length=0.15, axes_radius=0.004)
        for k, (name, body) in enumerate(self.cell.bodies.items()):
            colour = BODY_COLOURS[k % len(BODY_COLOURS)]
            scene.add_frame(f"/agents/{name}/base", wxyz=_wxyz(body.base),
                            position=body.base[:3, 3], axes_length=0.12, axes_radius=0.005)
            scene.add_label(f"/agents/{name}/base/label", name, position=(0.0, 0.0, 0.05))
            placed = body.link_poses({})
            self.links[name] = {}
            for link in body.shapes:
                at = placed[link.link]
                self.links[name][link.link] = scene.add_mesh_simple(
                    f"/agents/{name}/links/{link.link}", link.vertices, link.faces,
                    color=colour, wxyz=_wxyz(at), position=at[:3, 3])
            self.loads[name] = scene.add_box(f"/loads/{name}", color=LOAD_COLOUR,
                                             dimensions=(0.05, 0.05, 0.05), visible=False)
            self.terms[name] = scene.add_label(f"/terms/{name}", "", visible=False,
                                               position=body.base[:3, 3])
            self.current[name] = {}
        for pose in self.plan.poses:
            frame = np.eye(4)
            if pose.rpy is not None:
                from compiler.bodies.kinematics import rotation

                frame[:3, :3] = rotation((pose.rpy[0], pose.rpy[1], pose.rpy[2]))
            scene.add_frame(f"/poses/{pose.name}", wxyz=_wxyz(frame),
                            position=np.asarray(pose.position),
                            axes_length=0.06, axes_radius=0.003)
            scene.add_label(f"/poses/{pose.name}/label", pose.name, position=(0.0, 0.0, 0.04))
        agents = list(self.cell.bodies)
        for sphere in self.cell.spheres:
            colours = np.where(sphere.reached[:, None], REACHED, MISSED).astype(np.uint8)
            marker = SHAPES[agents.index(sphere.agent) % len(SHAPES)] if (
                sphere.agent in agents) else "square"
            self.clouds.append(scene.add_point_cloud(
                f"/reach/{sphere.pose}/{sphere.agent}/{sphere.tcp}",
                points=(sphere.points - sphere.centre).astype(np.float32), colors=colours,
                point_size=0.004, point_shape=marker, precision="float32",  # type: ignore[arg-type]
                position=sphere.centre, visible=sphere.best))
        self._camera(centre)
        self._gui()

    def _centre(self) -> np.ndarray:
        """The middle of the cell's box: the agents' bases (a human's head, too) and poses."""
        points = [b.base[:3, 3] for b in self.cell.bodies.values()]
        points += [b.base[:3, 3] + [0.0, 0.0, 1.7] for b in self.cell.bodies.values()
                   if b.kind == "human"]
        points += [np.asarray(p.position) for p in self.plan.poses]
        if not points:
            return np.zeros(3)
        box = np.asarray(points)
        return np.asarray(0.5 * (box.min(axis=0) + box.max(axis=0)))

    def _camera(self, centre: np.ndarray) -> None:
        camera = self.server.initial_camera
        camera.look_at = (float(centre[0]), float(centre[1]), float(centre[2]))
        camera.position = (float(centre[0]) - 0.3, float(centre[1]) - 2.4,
                           float(centre[2]) + 0.9)

    def _gui(self) -> None:
        gui = self.server.gui
        gui.configure_theme(control_width="large", show_share_button=False)
        s = self.plan.solver
        lines = [f"**{self.plan.spec.path}**: goal `{self.plan.goal}`, cost "
                 f"{self.plan.objective.cost:.3f}, makespan {self.plan.objective.makespan:.1f} s,"
                 f" {s.name} {s.status}", f"Reach points: {self.cell.source}; green reached, "
                 "red not."]
        lines += [f"- note: {n}" for n in list(s.notes) + self.cell.notes]
        gui.add_markdown("\n\n".join(lines))
        self.task = gui.add_dropdown("task", [REST, *self.tasks], initial_value=REST)
        self.step = gui.add_dropdown("step", ["-"], initial_value="-")
        self.panel = gui.add_markdown("Choose a task: every agent takes the configuration its "
                                      "cost for it was computed at.")
        with gui.add_folder("reach points"):
            self.show_points = {
                agent: gui.add_checkbox(agent, initial_value=True) for agent in self.cell.bodies}
        for agent, box in self.show_points.items():
            box.on_update(self._points_callback(agent))
        self.task.on_update(lambda _: self.show(self.task.value))
        self.step.on_update(lambda _: self._at(self.step.value))

    def _points_callback(self, agent: str) -> Any:
        return lambda _: self._points(agent)

    def _points(self, agent: str) -> None:
        on = bool(self.show_points[agent].value)
        for sphere, handle in zip(self.cell.spheres, self.clouds, strict=True):
            if sphere.agent == agent:
                handle.visible = on and sphere.best

    # -- the task selector --------------------------------------------------------------------

    def show(self, task: str, step: int | None = None) -> None:
        """Every agent in its configuration for this task (REST: all at rest)."""
        if task == REST:
            self._moments = []
            self.step.options = ["-"]
            self.step.value = "-"  # type: ignore[misc]
            for agent in self.cell.bodies:
                self._pose(agent, {})
                self.loads[agent].visible = False
                self.terms[agent].visible = False
            self.panel.content = "Every agent at rest."
            return
        self._moments = moments(self.plan, task)
        labels = [m.label for m in self._moments] or ["-"]
        chosen = 0 if step is None else step  # the task's first step, then as chosen
        self.step.options = labels
        self.step.value = labels[min(chosen, len(labels) - 1)]  # type: ignore[misc]
        self._at(self.step.value)

    def _at(self, label: str) -> None:
        task_name = self.task.value
        if task_name == REST:
            return
        task = next(t for t in self.plan.tasks if t.name == task_name)
        moment = next((m for m in self._moments if m.label == label), None)
        lines = [f"**{task.name}**: assigned to **{task.agent or 'nobody'}**"
                 + (f", {task.start:g} s to {task.end:g} s" if task.start is not None else ""),
                 ""]
        for agent, body in self.cell.bodies.items():
            cost = task.costs.get(agent)
            held = posture(cost, agent, moment) if (cost is not None and moment) else None
            self._pose(agent, held.q if held else {})
            line = terms_line(agent, cost, agent == task.agent) if cost else f"{agent}: -"
            where = held.label if held else "at rest (no configuration in the plan here)"
            lines.append(f"- {line}; {where}")
            short = short_terms(agent, cost, agent == task.agent) if cost else agent
            self._load_and_terms(agent, body, held, short)
        self.panel.content = "\n".join(lines)

    def _pose(self, agent: str, q: dict[str, float]) -> None:
        body = self.cell.bodies[agent]
        poses = body.link_poses(q)
        for link, handle in self.links[agent].items():
            pose = poses[link]
            handle.wxyz = _wxyz(pose)
            handle.position = pose[:3, 3]
        self.current[agent] = dict(q)

    def _load_and_terms(self, agent: str, body: Any, held: Any, line: str) -> None:
        load, label = self.loads[agent], self.terms[agent]
        if held is None or not held.tcps:
            load.visible = False
            label.position = self._label_place(body)
            label.text = line
            label.visible = True
            return
        frames = body.frame_poses(held.q, list(held.tcps))
        tcp = np.mean([frames[t][:3, 3] for t in held.tcps], axis=0)
        if held.load > 0:
            edge = max(0.03, min(0.2, (held.load / LOAD_DENSITY) ** (1 / 3) * 2.0))
            load.dimensions = (edge, edge, edge)
            load.wxyz = _wxyz(frames[held.tcps[0]])
            load.position = tcp
            load.visible = True
        else:
            load.visible = False
        extra = f" · holds {held.load:g} kg" if held.load > 0 else ""
        label.text = line + extra
        label.position = self._label_place(body)
        label.visible = True

    def _label_place(self, body: Any) -> np.ndarray:
        """Above the agent (a human's head), so two agents at one pose do not overlap."""
        lift = 2.0 if body.kind == "human" else 0.9
        return np.asarray(body.base[:3, 3] + np.array([0.0, 0.0, lift]))


def start(cell: Cell, port: int, *, task: str | None = None) -> tuple[viser.ViserServer, Scene]:
    """A viser server on 127.0.0.1:port (only this machine can connect) showing the cell."""
    import viser

    with contextlib.redirect_stdout(io.StringIO()):  # viser prints its own banner
        server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)
    scene = Scene(server, cell)
    if task is not None:
        scene.task.value = task  # type: ignore[misc]
    return server, scene


def task_names(cell: Cell) -> Sequence[str]:
    return [t.name for t in tasks_in_order(cell.plan)]
