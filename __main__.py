"""``python -m crowdwalk``: the command line."""

import sys

from crowdwalk.sims.cli.main import main

sys.exit(main())
