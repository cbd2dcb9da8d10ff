"""`python -m woz_console` runs the command line."""

import sys

from woz_console.cli import main

sys.exit(main())
