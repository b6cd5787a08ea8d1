import sys

from framekin.cli import main

sys.exit(main())
