"""The tail in 3-D in the browser: ``usrt-view DIR`` and :func:`view`, on viser
(``pip install 'usrt[viewer]'``).

The scene is the tail at one sample of a run -- links, disks, spine, the six cables on
their chords coloured by tension (slack: grey, dashed), the extension springs, the tip and
its trace, the body wrench when the run has one, the plan ghosted beside a plant's
achieved motion -- with a timeline, play / pause and speed, and a side panel with the
sample's time, taut sets, tensions and errors. :mod:`usrt.viewer.export` writes the same
scene as one HTML file that replays offline.

Only :func:`view` is imported with ``usrt``; viser is loaded when a viewer starts.
"""

DEFAULT_HOST, DEFAULT_PORT = "127.0.0.1", 8080


def view(solution, *, plant=None, can_log=None, host=DEFAULT_HOST, port=DEFAULT_PORT, speed=1.0, play=False,
         open_browser=True, block=True):
    """Show a :class:`usrt.Solution` (or the path of a ``usrt-run`` output folder) in
    the browser at ``http://host:port`` (port 0: any free port; the URL is printed).

    ``plant`` and ``can_log``: the paths of a plant.csv and a can_log.csv to show beside
    it (a folder brings its own). ``block``: serve until Ctrl-C, then stop; False
    returns the running :class:`usrt.viewer.app.Viewer` (``.close()`` stops it).

    :raises InputError: a file is missing or malformed; no server is started."""
    import os

    from usrt.viewer.viewed_run import ViewedRun, read_can_log, read_folder, read_plant

    if isinstance(solution, (str, os.PathLike)):
        run = read_folder(solution)
        if plant is not None:
            run.plant = read_plant(plant, run.solution.params)
        if can_log is not None:
            run.can_log = read_can_log(can_log)
    else:
        run = ViewedRun.of(solution, plant=plant, can_log=can_log)
    from usrt.viewer.app import Viewer

    viewer = Viewer(run, host=host, port=port, speed=speed, play=play)
    print(f"usrt-view: {run.name} at {viewer.url}", flush=True)
    if open_browser:
        import webbrowser

        webbrowser.open(viewer.url)
    if not block:
        return viewer
    try:
        viewer.wait()
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()
    return None
