"""``python -m simworld`` runs the command line."""

import sys

from simworld.cli import main

sys.exit(main())
