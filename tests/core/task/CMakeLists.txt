# tests for core/task
