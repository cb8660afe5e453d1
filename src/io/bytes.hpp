#pragma once
/// \file Internal: byte buffers sized from length fields of (possibly damaged) files.

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace aquaev::io::detail {

/// An allocator whose resize() leaves new bytes uninitialised: a buffer sized from a (possibly
/// corrupt) length field costs address space, not memory, until data is written into it.
template <class T>
struct DefaultInit : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = DefaultInit<U>;
  };
  DefaultInit() = default;
  template <class U>
  DefaultInit(const DefaultInit<U>&) noexcept {}  // NOLINT(google-explicit-constructor)
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};
/// A byte buffer that resize() does not zero.
using Bytes = std::vector<std::uint8_t, DefaultInit<std::uint8_t>>;

}  // namespace aquaev::io::detail
