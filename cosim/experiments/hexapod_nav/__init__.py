"""Paper 003's navigation experiment: Table 9's poses, Tables 12-13's parameter sets."""
