"""``python -m feature4irl_ros.cli``: the same as the ``feature4irl`` console script."""

import sys

from feature4irl_ros.cli import main

sys.exit(main())
