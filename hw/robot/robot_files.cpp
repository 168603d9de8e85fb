#include "hw/robot/robot_files.hpp"

#include "core/version.hpp"

namespace cocarry::hw {

std::filesystem::path robot_data_dir() { return std::filesystem::path(kSourceDir) / "hw" / "robot"; }

}  // namespace cocarry::hw
