# tests for core/perception
