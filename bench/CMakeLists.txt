# Benchmarks: built by default, never run by the test command.
