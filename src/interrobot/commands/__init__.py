"""The subcommands of the ``interrobot`` command line, one module each."""
