#ifndef POINTCULL_CLIENT_SDK_WIRE_UNINITIALIZED_VECTOR_H_
#define POINTCULL_CLIENT_SDK_WIRE_UNINITIALIZED_VECTOR_H_

// A std::vector whose resize() leaves new elements of trivial types uninitialised, for the codec's
// scratch arrays that are written in full before they are read: zero-filling them cost ~1.5 MB of
// stores per encoded VGA frame (0.1 ms of the 2 ms budget here).

#include <memory>
#include <type_traits>
#include <vector>

namespace pointcull::detail {

template <typename T>
struct DefaultInitAllocator : std::allocator<T> {
  template <typename U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <typename U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}

  template <typename U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;  // default-initialisation: no zeroing for trivial types
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    std::allocator_traits<std::allocator<T>>::construct(static_cast<std::allocator<T>&>(*this), p,
                                                        std::forward<Args>(args)...);
  }
};

template <typename T>
using UninitializedVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_WIRE_UNINITIALIZED_VECTOR_H_
