"""A seeded mutation fuzzer of scenario files and CLI arguments (see :mod:`tests.fuzz.mutate`)."""
