target_sources(cocarry_core PRIVATE chain.cpp)
