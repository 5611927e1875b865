"""``python -m usrt`` is ``usrt-run``."""

import sys

from usrt.cli import main

sys.exit(main())
