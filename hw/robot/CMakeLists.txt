target_sources(cocarry_hw PRIVATE robot_files.cpp urdf_loader.cpp)
