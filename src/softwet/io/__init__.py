"""Input and output: NetCDF results, TOML configuration."""
