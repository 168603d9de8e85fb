# cocarry_core_component(people <sources> DEPS ...)
