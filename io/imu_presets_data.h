// The text of config/imu-presets/*.json, compiled in by io/CMakeLists.txt
// (imu_presets_data.cc is generated in the build tree).
#pragma once

#include <vector>

namespace rtfgo::io {

struct ImuPresetText {
  const char* name;  // file name without .json
  const char* text;  // the file's JSON
};

// In grade order (consumer, industrial, tactical, navigation).
const std::vector<ImuPresetText>& imuPresetTexts();

}  // namespace rtfgo::io
