"""``python -m hailfem`` runs the command line."""

import sys

from hailfem.cli.main import main

sys.exit(main())
