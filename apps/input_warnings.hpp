#pragma once
/// \file What an input reader found missing, damaged or cut off, said on stderr (the commands that
/// read an input call these; `inspect` prints its own report).

#include <cstdio>

#include "aquaev/io/event_source.hpp"

namespace aquaev::app {

/// The problems found on opening (no index, a cut-off file, ...), one line each.
inline void warn_about_input(const io::SourceInfo& info) {
  for (const auto& w : info.warnings) std::fprintf(stderr, "aquaev: warning: %s\n", w.c_str());
}

/// The losses counted while reading (damaged chunks skipped, a cut-off tail not decoded), when
/// there were any.
inline void warn_about_losses(const io::SourceStats& s) {
  if (s.damaged_chunks == 0 && s.lost_messages == 0 && s.skipped_bytes == 0) return;
  std::fprintf(stderr,
               "aquaev: warning: input: %llu bytes not read or not decoded (%llu damaged chunks "
               "skipped, %llu messages known lost)\n",
               static_cast<unsigned long long>(s.skipped_bytes),
               static_cast<unsigned long long>(s.damaged_chunks),
               static_cast<unsigned long long>(s.lost_messages));
}

}  // namespace aquaev::app
