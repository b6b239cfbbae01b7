"""The `stretch-pref` command line: one module per subcommand, dispatched by main."""
