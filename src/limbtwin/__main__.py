import sys

from limbtwin.cli import main

sys.exit(main())
