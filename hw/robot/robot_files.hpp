#pragma once
#include <filesystem>

namespace cocarry::hw {

// Folder holding the shipped robot description (URDF) and calibration files.
std::filesystem::path robot_data_dir();

}  // namespace cocarry::hw
