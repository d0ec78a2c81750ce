"""``python -m pliss`` runs the command line."""

import sys

from pliss.cli import main

sys.exit(main())
