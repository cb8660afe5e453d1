# aquaev_representation: sources are listed here as the module is written.
