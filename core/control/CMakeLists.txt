# cocarry_core_component(control <sources> DEPS ...)
