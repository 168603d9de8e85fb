# cocarry_hw_dxl_emulator: servos answering on a pseudo-terminal, for tests, benchmarks and
# running the robot loop against the wire protocol without hardware.
add_library(cocarry_hw_dxl_emulator STATIC bus_emulator.cpp pty_bus.cpp device_backed_arm.cpp)
target_link_libraries(cocarry_hw_dxl_emulator PUBLIC cocarry_hw_dynamixel Threads::Threads)
