"""`python -m elisa_twin.cli`: the `elisa-twin` command."""

import sys

from elisa_twin.cli.main import main

sys.exit(main())
