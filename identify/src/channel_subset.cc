#include "channel_subset.h"

#include <algorithm>

#include "trms/errors.h"
#include "trms/log.h"

namespace trms {

std::array<bool, kNx> ParseChannelSubset(const std::string& list, const ChannelSubsetRule& rule) {
  const std::string field = std::string("`") + rule.field + "`: '" + list + "'";
  std::array<bool, kNx> ch{};
  try {
    ch = ParseStateColumns(list, rule.field);
  } catch (const InputError&) {
    throw InputError(field + " names an unknown channel " + rule.allowed_note);
  }
  bool any = false;
  for (int c = 0; c < kNx; ++c) {
    if (!ch[c]) continue;
    if (!rule.allowed(c)) {
      throw InputError(field + ": " + StateName(c) + " is not " + rule.not_allowed_as + " " +
                       rule.allowed_note);
    }
    any = true;
  }
  if (!any) throw InputError(field + " names no channel " + rule.allowed_note);
  return ch;
}

std::vector<int> SubsetSlotIndex(const SegmentData& data, const std::vector<int>& subset) {
  std::vector<int> index(static_cast<size_t>(data.num_channels), -1);
  for (int c = 0; c < data.num_channels; ++c) {
    const auto it = std::find(subset.begin(), subset.end(), data.channels[c]);
    if (it != subset.end()) index[c] = static_cast<int>(it - subset.begin());
  }
  return index;
}

}  // namespace trms
