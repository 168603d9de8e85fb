# tests for core/people
