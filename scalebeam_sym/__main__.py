import sys

from .cli.app import console_main

sys.exit(console_main())
