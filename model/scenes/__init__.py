"""Scene files (TOML) and their schema: keys, defaults, validation."""
