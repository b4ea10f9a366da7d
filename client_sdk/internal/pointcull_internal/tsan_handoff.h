#ifndef POINTCULL_INTERNAL_TSAN_HANDOFF_H_
#define POINTCULL_INTERNAL_TSAN_HANDOFF_H_

// Not public API: orders that a library keeps where ThreadSanitizer cannot see them, stated for
// TSan. Debian's gRPC is not instrumented: when it hands an object of ours from the thread that
// gave it to gRPC to the thread that calls us back (a reactor created on one gRPC thread, its
// OnReadDone on another), the order is real but made by absl::Mutex and atomics compiled without
// TSan. TsanHandoff(p) on the giving side, before the call that hands `p` to the library, and
// TsanTakeover(p) on the receiving side, before the first access, tell TSan what the library
// guarantees. Both do nothing (and touch no memory) in other builds.
//
// Use only where the library documents the order; everything between our own threads goes
// through our own locks, which TSan sees.

#if defined(__SANITIZE_THREAD__)
#define POINTCULL_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define POINTCULL_TSAN 1
#endif
#endif

#if defined(POINTCULL_TSAN)
#include <sanitizer/tsan_interface.h>
// Exported by the TSan runtime (gcc's and clang's), not declared by its header.
extern "C" void __tsan_ignore_thread_begin();
extern "C" void __tsan_ignore_thread_end();
#endif

namespace pointcull::detail {

inline void TsanHandoff([[maybe_unused]] const void* p) {
#if defined(POINTCULL_TSAN)
  __tsan_release(const_cast<void*>(p));
#endif
}

inline void TsanTakeover([[maybe_unused]] const void* p) {
#if defined(POINTCULL_TSAN)
  __tsan_acquire(const_cast<void*>(p));
#endif
}

/// While it lives, the memory accesses of this thread are not recorded (its synchronisation still
/// is). For a call into a library's inline code that works on the library's own objects, which its
/// other threads then use and free in an order TSan cannot see: gRPC's StartRead, StartWrite and
/// Finish, which run in the caller's thread, read gRPC's call and context and serialize the
/// message there. Nothing of ours may run inside (gRPC never calls a reaction from these).
class TsanIgnoreAccesses {
 public:
  TsanIgnoreAccesses() {
#if defined(POINTCULL_TSAN)
    __tsan_ignore_thread_begin();
#endif
  }
  ~TsanIgnoreAccesses() {
#if defined(POINTCULL_TSAN)
    __tsan_ignore_thread_end();
#endif
  }
  TsanIgnoreAccesses(const TsanIgnoreAccesses&) = delete;
  TsanIgnoreAccesses& operator=(const TsanIgnoreAccesses&) = delete;
};

}  // namespace pointcull::detail

#endif  // POINTCULL_INTERNAL_TSAN_HANDOFF_H_
