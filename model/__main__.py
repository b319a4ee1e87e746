"""``python -m model``: run scenarios from the shell."""

import sys

from model.cli import main

sys.exit(main())
