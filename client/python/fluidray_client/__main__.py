"""python3 -m fluidray_client: the same command line as build/bin/fluidray-client."""
import sys

from .session import main

sys.exit(main())
