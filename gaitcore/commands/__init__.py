"""The command line's subcommands, one thin module each: parse, call a library function,
print.  Library code never imports these modules."""
