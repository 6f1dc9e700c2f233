"""``python -m setbased`` runs the command line."""

import sys

from setbased.cli.main import main

sys.exit(main())
