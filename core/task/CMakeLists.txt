target_sources(cocarry_core PRIVATE)
