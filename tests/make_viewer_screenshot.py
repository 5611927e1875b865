"""Takes the README's picture of usrt-view (docs/viewer.png) with the browser tests'
tooling: the reference sweep, dynamic model, streamed to the simulated drives moving the
tail (--can --sim --plant), shown at t = 0.1 s in headless Chromium.

    .venv/bin/python tests/make_viewer_screenshot.py [docs/viewer.png]
"""

import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from headless_chromium import HeadlessChromium  # noqa: E402
from helpers import EXAMPLES, ROOT  # noqa: E402

from usrt.cli import main as usrt_run  # noqa: E402
from usrt.viewer.app import Viewer  # noqa: E402
from usrt.viewer.viewed_run import read_folder  # noqa: E402

HIDE_NOTICES = ("document.head.insertAdjacentHTML('beforeend', "
                "'<style>.mantine-Notifications-root{display:none}</style>')")


def main(out):
    with tempfile.TemporaryDirectory() as tmp:
        folder = os.path.join(tmp, "sweep")
        code = usrt_run(["--trajectory", os.path.join(EXAMPLES, "sweep.csv"), "--model", "dynamic", "--can", "--sim",
                         "--plant", "--out", folder, "--quiet"])
        if code != 0:
            return code
        with Viewer(read_folder(folder), port=0) as viewer, HeadlessChromium(width=1280, height=760) as browser:
            browser.open(viewer.url)
            browser.wait_for("document.body.innerText.includes('sample 1 of')")
            browser.evaluate(HIDE_NOTICES)
            viewer.show(0.1)
            browser.wait_for("document.body.innerText.includes('t = 0.1000 s')")
            browser.next_frames(5)
            png = browser.screenshot()
    with open(out, "wb") as f:
        f.write(png)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "docs", "viewer.png")))
