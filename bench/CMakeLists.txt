# Google Benchmark programs; speed targets are checked here, never in unit tests.
