# tests for core/control
