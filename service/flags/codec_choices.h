#ifndef POINTCULL_SERVICE_FLAGS_CODEC_CHOICES_H_
#define POINTCULL_SERVICE_FLAGS_CODEC_CHOICES_H_

#include <string>
#include <utility>
#include <vector>

#include "pointcull/codec.h"

namespace pointcull::flags {

/// Every codec by its wire name (CodecName), for FlagTable::Enum and EnumList: the programs that
/// take a codec accept the same names the SDK prints.
/// Thread-safety: a pure function.
inline std::vector<std::pair<std::string, Codec>> CodecChoices() {
  std::vector<std::pair<std::string, Codec>> choices;
  for (Codec c : {Codec::kVoxel, Codec::kDraco, Codec::kRaw, Codec::kPclOctree}) choices.emplace_back(CodecName(c), c);
  return choices;
}

}  // namespace pointcull::flags

#endif  // POINTCULL_SERVICE_FLAGS_CODEC_CHOICES_H_
