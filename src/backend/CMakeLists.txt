# aquaev_backend: sources are listed here as the module is written.
