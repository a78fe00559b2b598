"""The `elisa-twin` command line: the commands' registry, the parser generated from it, the analyses'
and the benchmark's handlers."""
