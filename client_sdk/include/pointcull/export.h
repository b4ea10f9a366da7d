#ifndef POINTCULL_EXPORT_H_
#define POINTCULL_EXPORT_H_

/// \file
/// The SDK's libraries are built with hidden symbols (-fvisibility=hidden): only what a public
/// header marks POINTCULL_EXPORT is part of their ABI, so internal helpers can change without a
/// robot's program noticing, and the loader has fewer symbols to resolve.

#if defined(__GNUC__) || defined(__clang__)
#define POINTCULL_EXPORT [[gnu::visibility("default")]]
#else
#define POINTCULL_EXPORT
#endif

#endif  // POINTCULL_EXPORT_H_
