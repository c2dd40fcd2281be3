# Benchmarks live in bench/ and are run by hand: see bench/README.md.
