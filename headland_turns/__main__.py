"""``python -m headland_turns``: the command-line planner (see ``cli``)."""

import sys

from headland_turns.tools.cli import main

sys.exit(main())
