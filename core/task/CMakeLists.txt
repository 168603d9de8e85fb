# cocarry_core_component(task <sources> DEPS ...)
