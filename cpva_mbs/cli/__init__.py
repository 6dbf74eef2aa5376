"""The ``cpva-mbs`` command (also ``python -m cpva_mbs``).

One module per subcommand -- :mod:`~cpva_mbs.cli.simulate`, :mod:`~cpva_mbs.cli.contact`, :mod:`~cpva_mbs.cli.rattle`,
:mod:`~cpva_mbs.cli.animate`, :mod:`~cpva_mbs.cli.design`, :mod:`~cpva_mbs.cli.linear`,
:mod:`~cpva_mbs.cli.run_up`, :mod:`~cpva_mbs.cli.startup`, :mod:`~cpva_mbs.cli.study`,
:mod:`~cpva_mbs.cli.optimize` -- each with ``add_parser(subparsers)`` and ``run(args) -> int``; :mod:`~cpva_mbs.cli.app` parses and
dispatches, :mod:`~cpva_mbs.cli.exit_codes` defines the exit codes (0 success, 2 bad input,
3 simulation failed, 130 interrupted) and :mod:`~cpva_mbs.cli.common` what several
subcommands share. Errors are one line on stderr, never a traceback.
"""
from cpva_mbs.cli.app import main
from cpva_mbs.cli.exit_codes import ExitCode

__all__ = ["ExitCode", "main"]
