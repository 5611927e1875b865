"""A run as one HTML file that replays offline: viser's recording of the scene (the
tail moving, the time label), embedded with viser's client in a single page with its own
play / pause, timeline and speed controls. The side panel is not recorded (viser records
the scene, not the GUI)."""

import os

import numpy as np

from usrt.atomic_files import atomic_open
from usrt.errors import InputError
from usrt.viewer.app import Scene, set_camera, start_server, stop_server

DEFAULT_FPS = 30.0
MAX_FRAMES = 3000  # beyond that the page gets slow to load; the frame rate is lowered to fit


def frame_samples(t, speed, fps, max_frames=MAX_FRAMES):
    """The samples of the recording's frames and each frame's duration (s of playback):
    ``fps`` frames per second of playback at ``speed`` (trajectory seconds per second),
    fewer when that would exceed ``max_frames``; a sample is never recorded twice in a
    row. Returns (samples, durations, fps used)."""
    t = np.asarray(t, float)
    span = float(t[-1] - t[0])
    if span == 0.0:
        return np.array([0]), np.array([0.0]), fps
    fps = min(fps, max_frames * speed / span)
    times = t[0] + np.arange(int(np.floor(span / speed * fps)) + 1) * speed / fps
    idx = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    idx = np.where(np.abs(t[idx - 1] - times) <= np.abs(t[idx] - times), idx - 1, idx)
    idx = np.append(idx, len(t) - 1)
    keep = np.append(True, idx[1:] != idx[:-1])
    idx = idx[keep]
    durations = np.append(np.diff(t[idx]) / speed, 0.0)
    return idx, durations, fps


def export_html(run, path, speed=1.0, fps=DEFAULT_FPS):
    """Write the replay of ``run`` to ``path`` (written whole or not at all); returns
    (frames, fps) recorded.

    :raises InputError: the directory of ``path`` does not exist."""
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise InputError(f"{path}: the directory {directory} does not exist")
    samples, durations, fps = frame_samples(run.t, speed, fps)
    server = start_server("127.0.0.1", 0)  # its scene API records; no browser connects
    try:
        set_camera(server, run)
        scene = Scene(server, run)
        scene.draw(int(samples[0]))
        serializer = server.get_scene_serializer()
        serializer.insert_sleep(float(durations[0]))
        for i, d in zip(samples[1:], durations[1:]):
            scene.draw(int(i))
            serializer.insert_sleep(float(d))
        html = serializer.as_html()
    finally:
        stop_server(server)
    with atomic_open(path) as f:
        f.write(html)
    return len(samples), fps
