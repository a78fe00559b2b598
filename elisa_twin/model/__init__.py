"""The rig's model: parameters (strict unit-typed TOML), scenarios, units, the MJCF build, where data lives."""
