# aquaev_eval: sources are listed here as the module is written.
