"""The viewer in a real browser: headless Chromium opens it, the scene arrives, the
timeline is scrubbed, and the screenshots show a drawn scene that moved; the exported
page replays with no server at all."""

import io
import os
import socket
import time

import numpy as np
import pytest

pytest.importorskip("viser", reason="the viewer needs viser (pip install 'usrt[viewer]')")

from headless_chromium import HeadlessChromium, find_chromium  # noqa: E402

import usrt  # noqa: E402
from helpers import EXAMPLES  # noqa: E402
from usrt.viewer.app import Viewer  # noqa: E402
from usrt.viewer.export import export_html  # noqa: E402
from usrt.viewer.viewed_run import read_folder  # noqa: E402

pytestmark = [pytest.mark.skipif(find_chromium() is None, reason="no Chromium on PATH (scripts/install-system-packages "
                                 "installs Debian's chromium)"),
              pytest.mark.wall_clock]

WIDTH, HEIGHT = 800, 500
SCENE = (slice(0, HEIGHT), slice(0, 480))  # left of the side panel
HIDE_NOTICES = ("document.head.insertAdjacentHTML('beforeend', "
                "'<style>.mantine-Notifications-root{display:none}</style>')")  # SwiftShader's notice


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("browser") / "sweep"
    usrt.run(os.path.join(EXAMPLES, "sweep.csv")).write(str(folder))
    return read_folder(folder)


def pixels(png):
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def drawn_fraction(image):
    """The fraction of the scene's pixels that are not the white background."""
    scene = image[SCENE]
    return float((np.abs(scene - 255.0).max(axis=-1) > 40).mean())


def drawn(image):
    """A scene is drawn (not blank), in colour: cables, springs, disks."""
    return 0.002 < drawn_fraction(image) < 0.6 and image[SCENE].std() > 10 and \
        (np.ptp(image[SCENE], axis=-1) > 60).sum() > 200


def moved(before, after):
    return (np.abs(after[SCENE] - before[SCENE]).max(axis=-1) > 40).mean() > 0.001


def screenshot_once(browser, ready, timeout=30.0):
    """The first screenshot for which ``ready(image)`` holds, else the last one taken when
    ``timeout`` s have passed: the scene's nodes come after the panel's text, and a loaded
    host draws them some frames later than a quiet one."""
    deadline = time.monotonic() + timeout
    while True:
        browser.next_frames()
        image = pixels(browser.screenshot())
        if ready(image) or time.monotonic() > deadline:
            return image


def test_the_viewer_in_chromium_draws_the_scene_and_follows_the_timeline(run):
    viewer = Viewer(run, port=0)
    port = viewer.server.get_port()
    try:
        # the browser closes first, its sockets with it: the server then stops without waiting on them
        with HeadlessChromium(width=WIDTH, height=HEIGHT) as browser:
            browser.open(viewer.url)
            browser.wait_for("document.body.innerText.includes('sample 1 of 501')")
            assert viewer.clients() == 1  # the page connected and reported its camera
            browser.evaluate(HIDE_NOTICES)
            before = screenshot_once(browser, drawn)

            i = viewer.show(0.25)  # scrub
            browser.wait_for("document.body.innerText.includes('t = 0.2500 s')")
            after = screenshot_once(browser, lambda image: drawn(image) and moved(before, image))
    finally:
        viewer.close()
    with pytest.raises(OSError), socket.create_connection(("127.0.0.1", port), timeout=2):
        pass  # the server is down

    # the server's state: every node of the tail, at sample 250's kinematics
    assert i == 250
    assert {f"/tail/cables/segment{k}/cable{j}" for k in (1, 2) for j in (1, 2, 3)} <= set(viewer.nodes)
    assert {"/tail/disks", "/tail/springs", "/tail/spine"} <= set(viewer.nodes)
    kin = usrt.Tail(run.solution.params).kinematics(run.solution.q[i])
    np.testing.assert_allclose(viewer.nodes["/tail/tip"].points[0], kin["disks"][-1], atol=2e-7)
    np.testing.assert_allclose(viewer.nodes["/tail/joints"].points, kin["joints"], atol=2e-7)

    # the screenshots: a scene is drawn (not blank), in colour, and it moved with the scrub
    assert after.shape == (HEIGHT, WIDTH, 3)
    for image in (before, after):
        assert 0.002 < drawn_fraction(image) < 0.6
        assert image[SCENE].std() > 10
        assert (np.ptp(image[SCENE], axis=-1) > 60).sum() > 200  # in colour: cables, springs, disks
    assert moved(before, after)


def test_the_exported_page_replays_offline(run, tmp_path):
    out = tmp_path / "tail.html"
    frames, _ = export_html(run, str(out), speed=0.25, fps=20)
    assert frames > 30
    # viser's player: its time box counts the recording's seconds as it plays; space pauses
    clock = "parseFloat(document.querySelector('input').value)"
    space = "window.dispatchEvent(new KeyboardEvent('keydown', {code: 'Space'}))"
    images = []
    with HeadlessChromium(width=WIDTH, height=HEIGHT) as browser:
        browser.open(out.as_uri())  # a file: no server, no network
        browser.evaluate(HIDE_NOTICES)
        for _ in range(2):
            first = browser.wait_for(f"document.querySelector('input') && {clock} > 0 && {clock}", timeout=30)
            # it plays by itself; the player loops, so the clock may come round past its start
            browser.wait_for(f"Math.abs({clock} - {first}) >= 0.3", timeout=30)
            browser.evaluate(space)  # pause, for a still picture
            browser.next_frames()
            images.append(pixels(browser.screenshot()))
            browser.evaluate(space)
    for image in images:
        assert 0.002 < drawn_fraction(image) < 0.6
        assert (np.ptp(image[SCENE], axis=-1) > 60).sum() > 200  # in colour
    assert moved(images[0], images[1])  # the tail moved
