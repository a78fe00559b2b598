"""The simulation: the co-simulation loop, its compiled inner loop, the blocks' kernel interface, the
rig plant's base step, the signals' registry, measurements and fault injection."""
