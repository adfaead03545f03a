// A subset of the state channels named by a comma-separated list, as the
// per-channel options take it (`fit_offsets`, `fit_speed_scale`), and the
// segment-cost slots of such a subset. Shared by offsets.cc and
// speed_scale.cc.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "trms/model.h"
#include "trms/shooting.h"

namespace trms {

// What a channel subset may hold: the field the list comes from, which
// channels are allowed, what a disallowed one is not ("an encoder angle")
// and the note of what is allowed ("(encoder offsets are fitted on ...)").
struct ChannelSubsetRule {
  const char* field;
  bool (*allowed)(int channel);
  const char* not_allowed_as;
  const char* allowed_note;
};

// "a,b" -> the channels; throws InputError naming `field` and the value for
// an unknown or disallowed name or an empty list.
std::array<bool, kNx> ParseChannelSubset(const std::string& list, const ChannelSubsetRule& rule);

// For each channel slot c < data.num_channels of a segment: the index of
// data.channels[c] in `subset`, or -1.
std::vector<int> SubsetSlotIndex(const SegmentData& data, const std::vector<int>& subset);

}  // namespace trms
