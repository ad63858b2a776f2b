"""swg case files (TOML) and the command-line runner."""
