"""``python -m cpva_mbs`` = the ``cpva-mbs`` command."""
import sys

from cpva_mbs.cli import main

sys.exit(main())
