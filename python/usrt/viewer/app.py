"""The viewer: a viser server that draws a :class:`usrt.viewer.viewed_run.ViewedRun` at a
time, with a timeline (slider, play / pause, speed, loop), the side panel and, with a CAN
log, the drives' commanded against actual positions.

The state a browser is sent is kept on the server: :attr:`Viewer.nodes` (every scene
node by its name), :attr:`Viewer.sample` and :attr:`Viewer.pose` (the sample and the
geometry drawn), so the tests check what the page shows without reading pixels.
"""

import contextlib
import io
import threading
import time

import numpy as np
import viser

from usrt import _core
from usrt.viewer import panel, scene
from usrt.viewer.tail_nodes import GhostTail, SolidTail

SPEEDS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0)
FRAME_PERIOD = 1.0 / 30.0  # s of wall time between frames while playing
MAX_FRAME_STEP = 0.1  # s of wall time one frame moves the timeline on, at most
FORCE_COLOUR, MOMENT_COLOUR = (31, 119, 180), (200, 40, 160)
TRACE_COLOUR, TRACE_PAST_COLOUR = (235, 190, 190), (200, 30, 30)
TRACE_POINTS = 2000  # samples the tip's path is drawn through, at most (what a frame sends)
ARROW_REACH = 0.12  # m: the largest force (and the largest moment) of the run is drawn this long
PLOT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")


def speed_text(speed):
    return f"{speed:g}x"


def start_server(host, port, label=None):
    """A viser server, without the banner it prints (the CLI prints the URL)."""
    with contextlib.redirect_stdout(io.StringIO()):
        return viser.ViserServer(host=host, port=port, label=label, verbose=False)


def stop_server(server):
    with contextlib.redirect_stdout(io.StringIO()):
        server.stop()


def set_camera(server, run):
    """Look down at 55 degrees from the +y side on everything the tip and the base span
    (the module on the left, the tail to the right), x (up, docs/model.md) up."""
    length = run.solution.params.n_links * run.solution.params.l_j2j
    tips = run.solution.tip[np.isfinite(run.solution.tip).all(axis=1)]
    points = np.vstack([np.zeros((1, 3)), [[0.0, 0.0, length]], tips])
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, radius = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 0.5 * length)
    elevation = np.radians(55.0)
    server.initial_camera.up = (1.0, 0.0, 0.0)
    server.initial_camera.look_at = tuple(centre)
    server.initial_camera.position = tuple(centre + 1.8 * radius * np.array([np.sin(elevation), np.cos(elevation), 0]))


class Scene:
    """The tail (and the plan, the trace, the wrench) drawn into a viser scene at a
    sample: the part the live viewer and the HTML export share."""

    def __init__(self, server, run):
        self.server, self.run = server, run
        s = run.solution
        self.params = s.params
        self.tail = _core.Tail(s.params)
        self.peak = run.peak_tension()
        self.sample, self.plant_index = None, None
        self.pose = None
        self.nodes = {}
        sc = server.scene
        sc.set_up_direction("+x")  # docs/model.md: e_x points up
        # plain lights, no environment map: its image-based lighting takes seconds to set up in a
        # software-rendered page (headless, remote desktops), and flat colours read better here
        sc.configure_default_lights(cast_shadow=False)
        sc.configure_environment_map(None)
        sc.add_light_ambient("/ambient", intensity=1.6)
        length = self.params.n_links * self.params.l_j2j
        self.nodes["/grid"] = sc.add_grid("/grid", width=2 * length, height=2 * length, plane="yz",
                                          cell_size=0.05, section_size=0.25, position=(-0.6 * length, 0, 0.5 * length))
        first = int(np.nonzero(s.solved)[0][0]) if s.solved.any() else None
        start = self._pose(s.q[first]) if first is not None else self._pose(np.zeros(self.tail.nq))
        plant = run.plant
        self.solid = SolidTail(sc, "/tail", self.params, start, self.peak,
                               has_tensions=s.model != "kinematic" or plant is not None)
        self.nodes.update({f"/tail/{k}": v for k, v in self.solid.handles.items()})
        self.ghost = None
        if plant is not None:
            self.ghost = GhostTail(sc, "/plan", self.params, start)
            self.nodes.update({f"/plan/{k}": v for k, v in self.ghost.handles.items()})
        # the drawn tail's tip: its whole path pale, up to now in red
        self.trace = self._tip_path()
        # a long run's path is drawn through at most TRACE_POINTS of its samples
        self.trace_samples = np.arange(0, len(self.trace), max(1, -(-len(self.trace) // TRACE_POINTS)))
        self.nodes["/trace/all"] = sc.add_line_segments("/trace/all", self._trace_segments(len(self.trace) - 1),
                                                        TRACE_COLOUR, thickness=1.5, thickness_units="screen")
        self.nodes["/trace/past"] = sc.add_line_segments("/trace/past", self._trace_segments(0), TRACE_PAST_COLOUR,
                                                         thickness=2.0, thickness_units="screen")
        if run.body_wrench is not None:
            w = run.body_wrench
            fmax, mmax = (np.nanmax(np.linalg.norm(w[:, a:a + 3], axis=1)) if np.isfinite(w).any() else 0.0
                          for a in (0, 3))
            self.arrow_scale = (ARROW_REACH / fmax if fmax > 0 else 0.0, ARROW_REACH / mmax if mmax > 0 else 0.0)
            self.nodes["/wrench"] = sc.add_arrows("/wrench", np.zeros((2, 2, 3)),
                                                  np.array([FORCE_COLOUR, MOMENT_COLOUR], np.uint8),
                                                  shaft_radius=0.002, head_radius=0.006, head_length=0.014)
        self.nodes["/time"] = sc.add_label("/time", "", position=(0.6 * length, 0.0, 0.0), anchor="bottom-left")
        self.nodes["/unsolved"] = sc.add_label("/unsolved", "", position=(0.0, 0.0, 0.0), visible=False)

    def _pose(self, q):
        return scene.Pose(self.tail.kinematics(q), self.params.tie_off)

    def _tip_path(self):
        """Per sample, the tip of the drawn tail (the plant's, with a plant): NaN where
        nothing is drawn."""
        run = self.run
        if run.plant is None:
            return np.where(run.solution.solved[:, None], run.solution.tip, np.nan)
        # the plant's tip at the cycle shown beside each sample
        tips = np.full((len(run.t), 3), np.nan)
        for i, t in enumerate(run.t):
            c = run.plant.index_at(t)
            if c is not None:
                tips[i] = self._pose(run.plant.q[c]).tip
        return tips

    def _trace_segments(self, i):
        """The path of the tip from the first sample to sample ``i``."""
        upto = self.trace_samples[self.trace_samples < i]
        p = self.trace[np.append(upto, i)]
        if len(p) < 2:
            return np.zeros((1, 2, 3))
        seg = scene.segments(p)
        seg = seg[np.isfinite(seg).all(axis=(1, 2))]  # an unsolved sample breaks the path
        return seg if len(seg) else np.zeros((1, 2, 3))

    def draw(self, i):
        """Draw sample ``i``: the solution's tail, or with a plant the plant's achieved
        tail at that time and the plan as a ghost."""
        run, s = self.run, self.run.solution
        self.sample = i
        solved = bool(s.solved[i])
        plan = self._pose(s.q[i]) if solved else None
        shown, T, taut = plan, (s.T[i] if s.model != "kinematic" else None), (s.taut[i] if s.has_taut else None)
        if run.plant is not None:
            self.plant_index = c = run.plant.index_at(s.t[i])
            shown = None if c is None else self._pose(run.plant.q[c])
            if c is not None:
                T, taut = run.plant.T[c], run.plant.taut[c]
            if plan is not None:
                self.ghost.show(plan)
            else:
                self.ghost.set_visible(False)
        self.pose = shown
        if shown is not None:
            self.solid.show(shown, T, taut)
        else:
            self.solid.set_visible(False)
        unsolved = self.nodes["/unsolved"]
        if not solved:
            unsolved.text = f"t = {s.t[i]:.4f} s: not solved ({s.status[i]})"
        elif shown is None:
            unsolved.text = f"t = {s.t[i]:.4f} s: the plant did not run at this time"
        unsolved.visible = shown is None
        self.nodes["/trace/past"].points = self._trace_segments(i)
        if run.body_wrench is not None:
            w, arrows = run.body_wrench[i], self.nodes["/wrench"]
            arrows.visible = bool(np.isfinite(w).all())  # none at an unsolved sample
            if arrows.visible:
                # both from o_1, the base frame's origin, about which the moment is taken
                points = np.zeros((2, 2, 3))
                points[0, 1] = self.arrow_scale[0] * w[:3]
                points[1, 1] = self.arrow_scale[1] * w[3:]
                arrows.points = points
        self.nodes["/time"].text = f"t = {s.t[i]:.3f} s"


class Viewer:
    """A running viewer of ``run`` on ``host:port`` (port 0: any free port). ``speed``:
    trajectory seconds per wall-clock second while playing. :meth:`close` stops it."""

    def __init__(self, run, host="127.0.0.1", port=8080, speed=1.0, play=False, loop=True):
        self.run = run
        self.server = start_server(host, port, label=f"usrt · {run.name}")
        try:
            self._lock = threading.RLock()
            set_camera(self.server, run)
            self.scene = Scene(self.server, run)
            self.speed = float(speed)
            self._build_gui(loop)
            self.show(float(run.t[0]))
            self.playing = False
            if play:
                self.play()
            self._stop = threading.Event()
            self._thread = threading.Thread(target=self._playback, name="usrt-view playback", daemon=True)
            self._thread.start()
        except BaseException:
            stop_server(self.server)
            raise

    # --- state the browser is sent ----------------------------------------------------

    @property
    def nodes(self):
        return self.scene.nodes

    @property
    def sample(self):
        return self.scene.sample

    @property
    def pose(self):
        """The geometry of the tail drawn (:class:`usrt.viewer.scene.Pose`), None when
        none is (an unsolved sample)."""
        return self.scene.pose

    @property
    def url(self):
        host = self.server.get_host()
        host = "localhost" if host in ("0.0.0.0", "::") else f"[{host}]" if ":" in host else host
        return f"http://{host}:{self.server.get_port()}"

    @property
    def time(self):
        return float(self.slider.value)

    def clients(self):
        """The browsers connected (each counts once its page has drawn a first frame)."""
        return len(self.server.get_clients())

    # --- timeline ---------------------------------------------------------------------

    def _build_gui(self, loop):
        gui, run = self.server.gui, self.run
        t = run.t
        gui.add_markdown(panel.run_text(run))
        step = float(np.min(np.diff(t))) if len(t) > 1 else 1.0
        with gui.add_folder("Timeline"):
            self.slider = gui.add_slider("t, s", min=float(t[0]), max=float(t[-1]) if len(t) > 1 else float(t[0]) + 1,
                                         step=step, initial_value=float(t[0]))
            self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            speeds = sorted(set(SPEEDS) | {self.speed})
            self.speed_menu = gui.add_dropdown("speed", [speed_text(v) for v in speeds],
                                               initial_value=speed_text(self.speed))
            self.loop_box = gui.add_checkbox("loop", initial_value=loop)
        with gui.add_folder("Sample"):
            self.sample_text = gui.add_markdown("")
        with gui.add_folder("Legend"):
            gui.add_html(panel.legend_html(run))
        self.can_plots = []  # one uPlot a motor: commanded against actual counts
        if run.can_log is not None:
            self._add_can_plots()

        @self.slider.on_update
        def _(_event):
            self._draw_at(self.slider.value)

        @self.play_button.on_click
        def _(_event):
            self.pause() if self.playing else self.play()

        @self.speed_menu.on_update
        def _(_event):
            self.speed = float(self.speed_menu.value.rstrip("x"))

    def _add_can_plots(self):
        log, gui = self.run.can_log, self.server.gui
        offset = log.offset if log.offset is not None else 0.0
        x = log.t - offset
        axis = "trajectory time, s" if log.offset is not None else "module time, s (the stream never started)"
        with gui.add_folder("Motors: commanded / actual", expand_by_default=False):
            for m, name in enumerate(log.motors):
                colour = PLOT_COLOURS[m % len(PLOT_COLOURS)]
                self.can_plots.append(gui.add_uplot(
                    data=(x, log.commanded[:, m], log.actual[:, m]),
                    series=({"label": axis}, {"label": "commanded", "stroke": "#777777", "dash": (6, 4), "width": 1.5},
                            {"label": "actual", "stroke": colour, "width": 1.5}),
                    scales={"x": {"time": False}}, title=f"{name}, counts", aspect=2.0))

    def _draw_at(self, t):
        with self._lock:
            i = self.run.index_at(t)
            if i == self.scene.sample:
                return
            with self.server.atomic():
                self.scene.draw(i)
                self.sample_text.content = panel.sample_text(self.run, i, self.scene.plant_index)

    def show(self, t):
        """Move the timeline to ``t`` (s; the nearest sample is drawn); the sample index."""
        self.slider.value = float(np.clip(t, self.run.t[0], self.run.t[-1]))
        self._draw_at(self.slider.value)
        return self.scene.sample

    def play(self):
        with self._lock:
            self.playing = True
            self.play_button.label, self.play_button.icon = "Pause", viser.Icon.PLAYER_PAUSE
            self._clock = time.monotonic()  # the timeline moves on from now

    def pause(self):
        """Stop playing; no frame is drawn after this returns."""
        with self._lock:
            self.playing = False
            self.play_button.label, self.play_button.icon = "Play", viser.Icon.PLAYER_PLAY

    def _playback(self):
        t0, t1 = float(self.run.t[0]), float(self.run.t[-1])
        while not self._stop.wait(FRAME_PERIOD):
            with self._lock:
                if not self.playing:
                    continue
                # a frame late (a busy machine) plays on from where it was rather than jump
                now = time.monotonic()
                elapsed, self._clock = min(now - self._clock, MAX_FRAME_STEP), now
                t = self.time + elapsed * self.speed
                if t > t1:
                    if self.loop_box.value and t1 > t0:
                        t = t0
                    else:
                        t = t1
                        self.pause()
                self.show(t)

    # --- life -------------------------------------------------------------------------

    def wait(self):
        """Serve until :meth:`close` (from another thread) or Ctrl-C (KeyboardInterrupt)."""
        while self._stop is not None and not self._stop.wait(0.25):
            pass

    def close(self):
        """Stop playing and stop the server (idempotent)."""
        stop = getattr(self, "_stop", None)
        if stop is not None:
            stop.set()
            self._thread.join()
            self._stop = None
            stop_server(self.server)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
