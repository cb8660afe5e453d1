# End-to-end: the real pipeline on simulated data (labels e2e + heavy; kept few).
aquaev_add_test(test_e2e_smoke SOURCES test_e2e_smoke.cpp
  DEPS aquaev::pipeline aquaev::sim_io aquaev::eval
  LABELS "e2e;heavy" TIMEOUT 900)
