# cocarry_core_component(perception <sources> DEPS ...)
