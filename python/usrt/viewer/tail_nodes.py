"""The viser scene nodes of one drawn tail, made once and moved to each pose.

:class:`SolidTail` is the tail itself: links, spine, joints, disks (with their holes),
the extension springs as coils, all six cables coloured by tension (slack: grey and
dashed; a kinematic run, which has no tensions: each cable in its number's colour) and
the tip. :class:`GhostTail` is a pale outline of a second pose (the plan, beside the
plant's achieved motion): spine, disk rims and cables.

Node names (under the root, e.g. ``/tail``): ``spine``, ``links``, ``joints``,
``holes``, ``disks`` (one batch, disk 0 the module's), ``springs``, ``cables/segment{k}/cable{j}``,
``tip``. The :attr:`handles` dict holds them by that name.
"""

import numpy as np
import trimesh
from viser import transforms

from usrt.viewer import scene

DISK_COLOUR, MODULE_COLOUR = (70, 130, 200), (90, 90, 100)
LINK_COLOUR, SPINE_COLOUR = (60, 60, 70), (20, 20, 25)
SPRING_COLOUR, TIP_COLOUR = (44, 160, 44), (200, 30, 30)
GHOST_COLOUR = (160, 175, 205)
CABLE_PX = (5.0, 2.5)  # segment 1 drawn wider than segment 2, which shares its holes
RIM_POINTS = 24
DISK_THICKNESS = 0.004  # m


def _rgb(colour, n):
    """Colours for ``n`` line segments, all one colour."""
    return np.broadcast_to(np.asarray(colour, np.uint8), (n, 2, 3)).copy()


class SolidTail:
    def __init__(self, server_scene, root, params, pose, peak_tension, has_tensions):
        """``pose``: a :class:`usrt.viewer.scene.Pose` to start from; ``peak_tension``
        (N) tops the colour scale; ``has_tensions`` False draws the cables by number."""
        self.scene, self.root = server_scene, root.rstrip("/")
        self.peak, self.has_tensions = peak_tension, has_tensions
        self.tie_off = list(params.tie_off)
        self.disk_radius = 1.3 * params.r_hl
        self.handles = {}
        s, r = server_scene, self.root
        self._add("spine", s.add_line_segments(f"{r}/spine", scene.segments(pose.spine()), SPINE_COLOUR,
                                               thickness=1.5, thickness_units="screen"))
        self._add("links", s.add_line_segments(f"{r}/links", pose.links(), LINK_COLOUR, thickness=0.012))
        self._add("joints", s.add_point_cloud(f"{r}/joints", pose.joints, LINK_COLOUR, point_size=0.016,
                                              point_shape="circle", precision="float32"))
        self._add("holes", s.add_point_cloud(f"{r}/holes", pose.holes.reshape(-1, 3), SPINE_COLOUR,
                                             point_size=0.005, point_shape="circle", precision="float32"))
        # the disks as one batch: their poses are props, sent as the lines' points are (a node's
        # own position and orientation reach the page by another path, and out of step in a replay)
        disk = trimesh.creation.cylinder(radius=self.disk_radius, height=DISK_THICKNESS, sections=32)
        colours = np.array([MODULE_COLOUR] + [DISK_COLOUR] * pose.n_links, np.uint8)
        self._add("disks", s.add_batched_meshes_simple(
            f"{r}/disks", disk.vertices, disk.faces, batched_wxyzs=self._wxyzs(pose), batched_positions=pose.disks,
            batched_colors=colours, opacity=0.55, lod="off", cast_shadow=False, receive_shadow=False))
        coils = self._coils(pose)
        self._add("springs", s.add_line_segments(f"{r}/springs", coils, SPRING_COLOUR, thickness=1.5,
                                                 thickness_units="screen"))
        for k, end in enumerate(self.tie_off):
            for j in range(3):
                n = end * scene.DASHES
                self._add(f"cables/segment{k + 1}/cable{j + 1}", s.add_line_segments(
                    f"{r}/cables/segment{k + 1}/cable{j + 1}", np.zeros((n, 2, 3)), _rgb(scene.SLACK_COLOUR, n),
                    thickness=CABLE_PX[min(k, 1)], thickness_units="screen"))
        self._add("tip", s.add_point_cloud(f"{r}/tip", pose.tip[None], TIP_COLOUR, point_size=0.014,
                                           point_shape="circle", precision="float32"))
        self.show(pose, None, None)

    def _add(self, name, handle):
        self.handles[name] = handle

    @staticmethod
    def _wxyzs(pose):
        """Each disk's orientation R_i as a unit quaternion (w, x, y, z)."""
        return np.array([transforms.SO3.from_matrix(R).wxyz for R in pose.rotations])

    @staticmethod
    def _coils(pose):
        return np.concatenate([scene.coil(a, b) for a, b in pose.springs()])

    def show(self, pose, T, taut):
        """Move to ``pose``; ``T`` (3, n_segments) N and ``taut`` (n_segments, 3) colour
        and dash the cables (None: no tensions known, cables by number)."""
        h = self.handles
        h["spine"].points = scene.segments(pose.spine())
        h["links"].points = pose.links()
        h["joints"].points = pose.joints
        h["holes"].points = pose.holes.reshape(-1, 3)
        h["disks"].batched_positions = pose.disks
        h["disks"].batched_wxyzs = self._wxyzs(pose)
        h["springs"].points = self._coils(pose)
        for k in range(len(self.tie_off)):
            for j in range(3):
                chords = pose.chords(k, j)
                node = h[f"cables/segment{k + 1}/cable{j + 1}"]
                if T is None or taut is None:
                    colour, pulls = scene.CABLE_COLOURS[j], True
                else:
                    pulls = bool(taut[k, j])
                    colour = scene.tension_colour(T[j, k], self.peak) if pulls else scene.SLACK_COLOUR
                node.points = scene.dashed(chords, duty=1.0 if pulls else scene.DASH_DUTY)
                node.colors = _rgb(colour, len(node.points))
        h["tip"].points = pose.tip[None]
        self.set_visible(True)

    def set_visible(self, visible):
        for handle in self.handles.values():
            handle.visible = visible


class GhostTail:
    """A pale outline of a pose: ``spine``, ``rims`` (the disks' edges) and ``cables``."""

    def __init__(self, server_scene, root, params, pose):
        self.root = root.rstrip("/")
        self.tie_off = list(params.tie_off)
        self.disk_radius = 1.3 * params.r_hl
        s, r = server_scene, self.root
        self.handles = {
            "spine": s.add_line_segments(f"{r}/spine", scene.segments(pose.spine()), GHOST_COLOUR, thickness=2.0,
                                         thickness_units="screen"),
            "rims": s.add_line_segments(f"{r}/rims", self._rims(pose), GHOST_COLOUR, thickness=1.5,
                                        thickness_units="screen"),
            "cables": s.add_line_segments(f"{r}/cables", self._cables(pose), GHOST_COLOUR, thickness=1.5,
                                          thickness_units="screen"),
        }

    def _rims(self, pose):
        a = np.linspace(0, 2 * np.pi, RIM_POINTS + 1)
        rims = [c + self.disk_radius * (np.outer(np.cos(a), R[:, 0]) + np.outer(np.sin(a), R[:, 1]))
                for c, R in zip(pose.disks, pose.rotations)]
        return np.concatenate([scene.segments(rim) for rim in rims])

    def _cables(self, pose):
        return np.concatenate([pose.chords(k, j) for k in range(len(self.tie_off)) for j in range(3)])

    def show(self, pose):
        h = self.handles
        h["spine"].points = scene.segments(pose.spine())
        h["rims"].points = self._rims(pose)
        h["cables"].points = self._cables(pose)
        self.set_visible(True)

    def set_visible(self, visible):
        for handle in self.handles.values():
            handle.visible = visible
