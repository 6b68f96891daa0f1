// Benchmarks of the fuzzy area (filled by its owner).
