# aquaev_frontend: sources are listed here as the module is written.
