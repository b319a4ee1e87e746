"""``python -m batch``: run, inspect and list sweeps."""

import sys

from batch.cli import main

sys.exit(main())
