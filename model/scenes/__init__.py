"""Scene files (TOML) and their schema: the tables (``schema``), the checks (``checks``),
loading with overrides (``load``) and the typed sections (``typed``)."""
